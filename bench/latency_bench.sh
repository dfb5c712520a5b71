#!/usr/bin/env bash
# The issue-6 latency/jitter benchmark: `jointnet bench latency` for every transport x reliability
# (shm, udp, datasharing x reliable, best-effort), DURATION s each at 1 kHz, each beside its own
# same-run ping-pong floor (the mean of a ping-pong before and one after the loop), then one Markdown table (the bench/RESULTS.md "Latency and jitter" rows).
#   bench/latency_bench.sh BUILD_DIR DOMAIN_BASE [DURATION_S] [RT_PRIORITY] [OUT_DIR]
# Env SUMMARY_MD: append the `make bench` row of issue 14's target 3 (udp, reliable: the nodes'
# default transport) to this file.
# RT_PRIORITY > 0: plant, agents and ping-pong under SCHED_FIFO at that priority and mlockall
# (root). Domains DOMAIN_BASE .. DOMAIN_BASE+5. Outputs (latency.json, plots) under OUT_DIR/<t>_<r>.
set -euo pipefail
build=${1:?build dir}; base=${2:?domain base}; dur=${3:-60}; prio=${4:-0}
out=${5:-$(mktemp -d /tmp/jointnet_latency_bench.XXXXXX)}
mkdir -p "$out"
rt=(); [[ "$prio" -gt 0 ]] && rt=(--rt-priority "$prio" --mlockall)
echo "# $(date -u +%FT%TZ) nproc=$(nproc) $(lscpu | grep 'Model name' | sed 's/  */ /g') build=$build duration=${dur}s prio=$prio out=$out" >&2
i=0
for t in shm udp datasharing; do
  for r in reliable best-effort; do
    d="$out/${t}_${r}"
    echo "## $t $r: load before $(cut -d' ' -f1-3 /proc/loadavg)" | tee "$d.load" >&2
    "$build/deploy/jointnet" bench latency --transport "$t" --reliability "$r" --duration "$dur" \
      --domain $((base + i)) --out "$d" --quiet "${rt[@]}" >"$d.txt" 2>&1 || { echo "FAILED: $t $r (see $d.txt)" >&2; }
    echo "load after $(cut -d' ' -f1-3 /proc/loadavg)" >>"$d.load"
    fastdds shm clean >/dev/null 2>&1 || true
    i=$((i + 1))
  done
done
/usr/bin/python3 - "$out" "${SUMMARY_MD:-}" <<'PY'
import json, os, sys
out, md = sys.argv[1], sys.argv[2]
print("| transport | reliability | loop p50 | p90 | p99 | p99.9 | max | ping-pong p50 before / after the loop (p99 before) | loop/floor p50 (floor: their mean) "
      "| plant→agent / compute / agent→plant p50 | tick period σ | missed ticks | states lost / commands missing | load (1 min, before→after) |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for t in ("shm", "udp", "datasharing"):
    for r in ("reliable", "best-effort"):
        d = f"{out}/{t}_{r}"
        load = open(f"{d}.load").read().split() if os.path.exists(f"{d}.load") else []
        try:
            j = json.load(open(f"{d}/latency.json"))
        except Exception:
            print(f"| {t} | {r} | FAILED: see {d}.txt |")
            continue
        a = j["analysis"]; h = a["all_joints"]; L = h["loop_us"]; pp = j["pingpong"]["rtt_us"]
        pa = (j.get("pingpong_after") or {}).get("rtt_us") or {}
        after = f"{pa['p50']:.0f}" if isinstance(pa.get("p50"), (int, float)) else "-"
        lost = sum(p["states_lost"] or 0 for p in a["per_joint"])
        missing = sum(p["commands_missing"] for p in a["per_joint"])
        l_before = load[load.index("before") + 1] if "before" in load else "?"
        l_after = load[load.index("after") + 1] if "after" in load else "?"
        print(f"| {t} | {r} | {L['p50']:.0f} | {L['p90']:.0f} | {L['p99']:.0f} | {L['p999']:.0f} | {L['max']:.0f} "
              f"| {pp['p50']:.0f} / {after} ({pp['p99']:.0f}) | **{j['loop_over_floor_p50']:.2f}** "
              f"| {h['plant_to_agent_us']['p50']:.0f} / {h['agent_compute_us']['p50']:.0f} / {h['agent_to_plant_us']['p50']:.0f} "
              f"| {a['tick']['period_stddev_us']:.1f} | {a['missed_ticks']} ({a['missed_ticks_pct']:.2f} %) "
              f"| {lost} / {missing} | {l_before}→{l_after} |")
try:
    j = json.load(open(f"{out}/udp_reliable/latency.json"))  # the nodes' default transport
    a = j["analysis"]; L = a["all_joints"]["loop_us"]
    met = a["missed_ticks_pct"] < 0.1 and L["p99"] < 500 and j["loop_over_floor_p50"] <= 1.3
    if md:
        with open(md, "a") as f:
            f.write(f"| 3. Realtime 1 kHz (udp, reliable: the default): < 0.1 % missed ticks, loop p99 < 500 us, "
                    f"p50 <= 1.3x the floor | {a['missed_ticks_pct']:.3f} % missed, p99 {L['p99']:.0f} us, "
                    f"p50 {L['p50']:.0f} us = {j['loop_over_floor_p50']:.2f}x | ping-pong p50 "
                    f"{j.get('floor_p50_us') or j['pingpong']['rtt_us']['p50']:.0f} us (the mean of "
                    f"before and after the loop), same run | {'met' if met else '**not met**'} |\n")
except (OSError, KeyError):
    pass
PY
