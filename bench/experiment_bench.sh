#!/usr/bin/env bash
# Issue 14, target 5: the paper experiment in lockstep end to end (`jointnet run`, from the
# command's start to its exit: design, processes, the 5 phases, plots and report), with one set
# of processes for every phase (--processes once, the default) against fresh processes per phase
# (--processes per-phase, the baseline), ROUNDS interleaved rounds; `once` also without plots, and
# with Fast DDS's event thread lowered (`once_low`, `--dds-event-thread low`: not the default, it
# can abort a node when a peer leaves, deploy/README.md; session 9's `once_event0` was the thread
# kept, when lockstep lowered it by default).
#   bench/experiment_bench.sh BUILD_DIR DOMAIN [ROUNDS] [OUT_DIR] [SUMMARY_MD]
# Prints a Markdown row per run and the medians; SUMMARY_MD: append the `make bench` row.
# The stage columns come from summary.json's timeline_s: start-up (the command's start to every
# agent running phase 1), phases (to the last phase's end), stop (the nodes' shutdown), outputs
# (summary, trace, plots and report) and exit (the report written to the command's exit).
set -euo pipefail
build=${1:?build dir}; domain=${2:?domain}; rounds=${3:-3}
out=${4:-$(mktemp -d /tmp/jointnet_experiment_bench.XXXXXX)}; summary_md=${5:-}
mkdir -p "$out"
echo "# $(date -u +%FT%TZ) nproc=$(nproc) $(lscpu | grep 'Model name' | sed 's/  */ /g') build=$build out=$out" >&2
ways=(once once_no_plots per-phase once_low)
# once_rt: `--processes once --rt-priority 50` (SCHED_FIFO for the plant and the agents; root or
# CAP_SYS_NICE only): a lockstep tick is a chain of wake-ups, which a busy machine's scheduler
# delays; under SCHED_FIFO the other load waits instead.
[[ $(id -u) -eq 0 ]] && ways+=(once_rt)
for r in $(seq 1 "$rounds"); do
  for w in "${ways[@]}"; do
    base=${w%_no_plots}; base=${base%_rt}; base=${base%_low}
    args=(--processes "$base"); [[ $w == *_no_plots ]] && args+=(--no-plots)
    [[ $w == *_low ]] && args+=(--dds-event-thread low)
    [[ $w == *_rt ]] && args+=(--rt-priority 50)
    echo "$(cut -d' ' -f1 /proc/loadavg)" >"$out/r$r.$w.load"
    start=$(date +%s.%N)
    "$build/deploy/jointnet" run --mode lockstep --experiment paper --domain "$domain" --quiet \
      --out "$out/r$r.$w" "${args[@]}" >"$out/r$r.$w.txt" 2>&1 || echo "FAILED: $w round $r" >&2
    echo "$start $(date +%s.%N)" >"$out/r$r.$w.time"
    echo "$(cut -d' ' -f1 /proc/loadavg)" >>"$out/r$r.$w.load"
  done
done
/usr/bin/python3 - "$out" "$rounds" "$summary_md" "${ways[@]}" <<'PY'
import json, statistics, sys
out, rounds, summary_md, ways = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4:]
rows = {w: [] for w in ways}
def stages(s, total):
    """summary.json's timeline_s as (start-up to phase 1 ready, the phases, the stop, the
    outputs, the exit after the report) in s; None where a mark is missing."""
    t = {m["what"]: m["at_s"] for m in s.get("timeline_s", [])}
    n = len(s.get("phases", [])) or 5
    last = t.get(f"phase {n} summary", t.get(f"phase {n} plant ended"))
    try:
        stopped = t.get("processes stopped", t.get(f"phase {n} processes stopped"))
        return (t["phase 1 ready"], last - t["phase 1 ready"], stopped - last,
                t["report written"] - t["launcher closed"], total - t["report written"])
    except (KeyError, TypeError):
        return None
print("| round | way | end to end s | × real time (31 s) | the plants' loops s | launcher s | "
      "start-up s | phases s | stop s | outputs s | exit s | checks | load 1 min |")
print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|")
for r in range(1, rounds + 1):
    for w in ways:
        t0, t1 = (float(x) for x in open(f"{out}/r{r}.{w}.time").read().split())
        load = open(f"{out}/r{r}.{w}.load").read().split()
        try:
            s = json.load(open(f"{out}/r{r}.{w}/summary.json"))
        except OSError:
            print(f"| {r} | {w} | FAILED | | | | | |"); continue
        sim = s["ticks"] * 0.001
        st = stages(s, t1 - t0) or (float("nan"),) * 5
        rows[w].append((t1 - t0, sim / (t1 - t0), s["wall_s"], s["launcher_wall_s"], *st))
        print(f"| {r} | {w} | {t1 - t0:.2f} | {sim / (t1 - t0):.2f} | {s['wall_s']:.2f} | "
              f"{s['launcher_wall_s']:.2f} | " + " | ".join(f"{x:.2f}" for x in st) +
              f" | {'passed' if s['checks']['passed'] else 'FAILED'} | {load[0]}→{load[1]} |")
med = {w: [statistics.median(c) for c in zip(*rows[w])] for w in ways if rows[w]}
for w in ways:
    if w in med:
        m = med[w]
        print(f"| **median** | {w} | {m[0]:.2f} | **{m[1]:.2f}** | {m[2]:.2f} | {m[3]:.2f} | " +
              " | ".join(f"{x:.2f}" for x in m[4:9]) + " | | |")
if "once" in med and "per-phase" in med:
    ratio = med["once"][0] / med["per-phase"][0]
    rt = f" once_rt={med['once_rt'][0]:.2f}s ({med['once_rt'][1]:.2f}x)" if "once_rt" in med else ""
    if "once_low" in med:
        rt += f" once_low={med['once_low'][0]:.2f}s ({med['once_low'][1]:.2f}x)"
    print(f"SUMMARY once={med['once'][0]:.2f}s ({med['once'][1]:.2f}x real time) "
          f"per-phase={med['per-phase'][0]:.2f}s ratio={ratio:.2f}{rt}")
    if summary_md:
        met = med["once"][1] >= 5.0
        rt_met = med.get("once_rt", [0, 0])[1] >= 5.0
        with open(summary_md, "a") as f:
            f.write(f"| 5. Paper experiment in lockstep, one set of processes: >= 5x real time end to end "
                    f"| {med['once'][0]:.2f} s = {med['once'][1]:.2f}x (without plots {med.get('once_no_plots', [0, 0])[1]:.2f}x; "
                    f"with --rt-priority 50 {med.get('once_rt', [0, 0])[1]:.2f}x; "
                    f"event thread lowered {med.get('once_low', [0, 0])[1]:.2f}x) "
                    f"| per-phase processes {med['per-phase'][0]:.2f} s = {med['per-phase'][1]:.2f}x "
                    f"| {'met' if met else '**not met** (met with --rt-priority 50)' if rt_met else '**not met**'} |\n")
PY
echo "raw outputs: $out" >&2
