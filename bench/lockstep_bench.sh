#!/usr/bin/env bash
# Issue 14, target 2: the lockstep tick beside the same-run DDS ping-pong RTT, and the CPU time a
# tick costs (every process of the loop), in ROUNDS interleaved rounds. Each round:
#  1. jointnet-pingpong --role pong and --role ping, two processes (JointState ping / JointCommand
#     pong, the loop's profiles and paths: the pong answers in its DDS listener as the agent
#     does), 1000 and then 5000 round trips: the RTT p50 of the long run, and the CPU time of a
#     round trip (long minus short over the 4000 extra round trips), of each side and both;
#  2. for each way of WAYS: deploy/tools/run_local.sh lockstep SHORT_S and then 3 × SHORT_S
#     seconds (plant + 4 agents + designer; ROBOT/JOINTS/GAINS as run_local.sh takes them): the
#     plant's tick_wall_us p50 is the tick; the CPU time of the whole run (user + sys of every
#     process, /usr/bin/time) of the long run minus the short one, over the extra ticks, is the
#     CPU per tick without start-up and design. On C cores the loop cannot tick faster than CPU
#     per tick / C: the floor the tick is compared to. A second table splits that CPU per
#     process (run_local.sh's CPU_OUT): the plant, each agent, the designer, beside the
#     ping-pong's two sides.
#   bench/lockstep_bench.sh BUILD_DIR DOMAIN [ROUNDS] [RT_PRIORITY] [SHORT_S] [OUT_DIR]
# Env SUMMARY_MD: append the `make bench` row of target 2 to this file.
# RT_PRIORITY > 0 runs the ping-pong, the plant and the agents under SCHED_FIFO (root). Uses
# domains DOMAIN..DOMAIN+2. Prints one Markdown row per round and way, and the medians per way.
# Env WAYS (default "default baseline"), each one of:
#   default    the nodes' defaults (the agent computes its command in its DDS listener);
#   baseline   the path before issue 14 (`jointnet-agent --compute-in node`: the listener queues
#              the state and wakes the node's thread, which computes and writes);
#   low        the nodes' defaults with Fast DDS's event thread lowered (`--dds-event-thread low`:
#              nice 19; not the default since session 10, deploy/README.md; no effect under
#              RT_PRIORITY > 0). Each round then also runs a 5000-round-trip ping-pong with
#              `--dds-event-thread low`, the floor with the same setting (column "RTT low").
#   shm        the nodes' defaults on the shared-memory profile (plant and agents with
#              `--profile shm_udp`: the default profile before session 8, which has no shared
#              memory since; deploy/qos/jointnet_qos.xml says why). The ping-pong of every round
#              keeps the default profile.
# (A third way, the lockstep plant woken once per tick instead of at every command, was measured
# in session 7 at 1.00-1.01x the tick and 0.98x the CPU, and not kept: bench/RESULTS.md.)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:?build dir}; domain=${2:?domain}; rounds=${3:-3}; prio=${4:-0}; short=${5:-5}
out=${6:-$(mktemp -d /tmp/jointnet_lockstep_bench.XXXXXX)}
ways=${WAYS:-default baseline}
mkdir -p "$out"
rt=(); [[ "$prio" -gt 0 ]] && rt=(chrt -f "$prio")
echo "# $(date -u +%FT%TZ) nproc=$(nproc) $(lscpu | grep 'Model name' | sed 's/  */ /g') build=$build" \
  "prio=$prio short=${short}s ways=[$ways] out=$out" >&2
flags() {  # flags WAY: sets AGENT_FLAGS
  case $1 in
    default) AGENT_FLAGS=""; NODE_FLAGS="" ;;
    baseline) AGENT_FLAGS="--compute-in node"; NODE_FLAGS="" ;;
    low) AGENT_FLAGS=""; NODE_FLAGS="--dds-event-thread low" ;;
    shm) AGENT_FLAGS=""; NODE_FLAGS="--profile shm_udp" ;;
    *) echo "unknown way '$1' in WAYS (default, baseline, low, shm)" >&2; exit 64 ;;
  esac
  export AGENT_FLAGS NODE_FLAGS
}
run() {  # run NAME SECONDS DOMAIN: one lockstep run, its summary and its CPU time
  CPU_OUT="$out/$1.roles" /usr/bin/time -f "%U %S" -o "$out/$1.cpu" "$here/deploy/tools/run_local.sh" "$build" lockstep \
    "$2" "$3" "$prio" >"$out/$1.json" 2>"$out/$1.err"
}
for r in $(seq 1 "$rounds"); do
  echo "$(cut -d' ' -f1-3 /proc/loadavg)" >"$out/r$r.load"
  for c in 1000 5000; do
    # The two sides as two processes, each timed: the pong answers in its DDS listener, as an
    # agent does, so its CPU per round trip is the agent's share of one.
    /usr/bin/time -f "%U %S" -o "$out/r$r.pong$c.cpu" "${rt[@]}" "$build/deploy/jointnet-pingpong" \
      --role pong --domain "$domain" --quiet &
    timer=$!
    /usr/bin/time -f "%U %S" -o "$out/r$r.ping$c.cpu" "${rt[@]}" "$build/deploy/jointnet-pingpong" \
      --role ping --domain "$domain" --count "$c" --warmup 500 --quiet --json "$out/r$r.pingpong$c.json" >/dev/null
    pkill -TERM -P "$timer" jointnet-pingpo || true  # the pong itself, not its timer
    wait "$timer"
  done
  if [[ " $ways " == *" low "* ]]; then
    "${rt[@]}" "$build/deploy/jointnet-pingpong" --role both --domain "$domain" --count 5000 \
      --warmup 500 --quiet --dds-event-thread low --json "$out/r$r.pingpong_low.json" >/dev/null
  fi
  for w in $ways; do
    flags "$w"
    run "r$r.$w.short" "$short" $((domain + 1))
    run "r$r.$w.long" $((3 * short)) $((domain + 2))
  done
  echo "$(cut -d' ' -f1-3 /proc/loadavg)" >>"$out/r$r.load"
done
/usr/bin/python3 - "$out" "$rounds" "$(nproc)" $ways <<'PY'
import json, statistics, sys
out, rounds, cores, ways = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4:]
def summary(name):
    return json.loads(open(f"{out}/{name}.json").read().strip().splitlines()[-1])
def cpu(name):
    u, s = open(f"{out}/{name}.cpu").read().split()[-2:]
    return float(u) + float(s)
def roles(name):  # run_local.sh's CPU_OUT: CPU seconds per role
    r = {}
    for line in open(f"{out}/{name}.roles"):
        role, u, s = line.split()
        r[role] = float(u) + float(s)
    return r
joints = int(__import__("os").environ.get("JOINTS", "4"))
rows = {w: [] for w in ways}
split = {w: [] for w in ways}
import os
low_rtt = "low" in ways
print("| round | way | ping-pong RTT p50 µs | CPU per RTT µs | tick p50 µs | tick / RTT | CPU per tick "
      "µs (all processes) | floor = CPU / cores µs | tick / floor | n × CPU per RTT / cores µs "
      "| real-time factor |" + (" RTT low p50 µs | tick / RTT low |" if low_rtt else "") +
      " load 1 min (before→after) |")
print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|" + ("---:|---:|" if low_rtt else "") + "---|")
for r in range(1, rounds + 1):
    rtt = json.load(open(f"{out}/r{r}.pingpong5000.json"))["rtt_us"]["p50"]
    cpu_ping = (cpu(f"r{r}.ping5000") - cpu(f"r{r}.ping1000")) / 4000 * 1e6
    cpu_pong = (cpu(f"r{r}.pong5000") - cpu(f"r{r}.pong1000")) / 4000 * 1e6
    cpu_rtt = cpu_ping + cpu_pong
    load = open(f"{out}/r{r}.load").read().split()
    rtt_low = (json.load(open(f"{out}/r{r}.pingpong_low.json"))["rtt_us"]["p50"]
               if low_rtt else float("nan"))
    for w in ways:
        s, l = summary(f"r{r}.{w}.short"), summary(f"r{r}.{w}.long")
        tick = l["tick_wall_us"]["p50"]
        per_tick = (cpu(f"r{r}.{w}.long") - cpu(f"r{r}.{w}.short")) / (l["ticks"] - s["ticks"]) * 1e6
        floor = per_tick / cores
        law = joints * cpu_rtt / cores
        rows[w].append((rtt, cpu_rtt, tick, tick / rtt, per_tick, floor, tick / floor, law,
                        l["realtime_factor"], rtt_low, tick / rtt_low))
        rs, rl = roles(f"r{r}.{w}.short"), roles(f"r{r}.{w}.long")
        d = {k: (rl[k] - rs[k]) / (l["ticks"] - s["ticks"]) * 1e6 for k in rl}
        agents = sum(v for k, v in d.items() if k.startswith("agent"))
        split[w].append((cpu_pong, cpu_ping, d["plant"], agents / joints, agents, agents / cores,
                         agents / cores / rtt, d["designer"], per_tick - sum(d.values())))
        extra = f" {rtt_low:.1f} | {tick / rtt_low:.2f} |" if low_rtt else ""
        print(f"| {r} | {w} | {rtt:.1f} | {cpu_rtt:.1f} | {tick:.1f} | {tick / rtt:.2f} | {per_tick:.1f} "
              f"| {floor:.1f} | {tick / floor:.2f} | {law:.1f} | {l['realtime_factor']:.2f} |{extra}"
              f" {load[0]}→{load[3]} |")
base = ways[-1]
mb = [statistics.median(c) for c in zip(*rows[base])]
for w in ways:
    m = [statistics.median(c) for c in zip(*rows[w])]
    extra = f" {m[9]:.1f} | {m[10]:.2f} |" if low_rtt else ""
    print(f"| **median** | {w} | {m[0]:.1f} | {m[1]:.1f} | {m[2]:.1f} | **{m[3]:.2f}** | {m[4]:.1f} "
          f"| {m[5]:.1f} | {m[6]:.2f} | {m[7]:.1f} | {m[8]:.2f} |{extra} |")
# Where a tick's CPU goes, per process (run_local.sh's CPU_OUT; long minus short run, per extra
# tick), beside the ping-pong's two sides (long minus short, per extra round trip). The pong
# answers in its listener as an agent does: its CPU per round trip is one agent's share of one.
# "agents / cores": the time n agents alone need per tick on C cores, whatever the plant costs.
print()
print("| round | way | pong CPU per RTT µs | ping CPU per RTT µs | plant CPU per tick µs | agent CPU "
      "per tick µs (mean of n) | n agents' CPU per tick µs | agents' CPU / cores µs | "
      "agents' CPU / cores / RTT | designer µs | rest µs |")
print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
for w in ways:
    for r, x in enumerate(split[w], 1):
        print(f"| {r} | {w} | " + " | ".join(f"{v:.2f}" if i == 6 else f"{v:.1f}"
                                            for i, v in enumerate(x)) + " |")
for w in ways:
    m = [statistics.median(c) for c in zip(*rows[w])]
    x = [statistics.median(c) for c in zip(*split[w])]
    print(f"| **median** | {w} | " + " | ".join(f"**{v:.2f}**" if i == 6 else f"{v:.1f}"
                                               for i, v in enumerate(x)) + " |")
    print(f"SUMMARY way={w} tick/RTT={m[3]:.2f} tick_p50={m[2]:.1f}us rtt_p50={m[0]:.1f}us "
          f"cpu_per_rtt={m[1]:.1f}us cpu_per_tick={m[4]:.1f}us floor={m[5]:.1f}us "
          f"tick/floor={m[6]:.2f} tick_vs_{base}={m[2] / mb[2]:.2f} cpu_vs_{base}={m[4] / mb[4]:.2f}"
          f" pong_cpu_per_rtt={x[0]:.1f}us plant_cpu_per_tick={x[2]:.1f}us"
          f" agent_cpu_per_tick={x[3]:.1f}us agents_over_cores_per_rtt={x[6]:.2f}"
          + (f" rtt_low={m[9]:.1f}us tick/rtt_low={m[10]:.2f}" if low_rtt else ""))
    md = os.environ.get("SUMMARY_MD")
    if md and w == ways[0]:
        with open(md, "a") as f:
            f.write(f"| 2. Lockstep tick <= 1.5x the same-run ping-pong RTT | tick p50 {m[2]:.1f} us = "
                    f"{m[3]:.2f}x RTT ({m[0]:.1f} us); {m[6]:.2f}x its CPU floor ({m[5]:.1f} us); "
                    f"the {joints} agents alone need {x[5]:.1f} us of the {cores} cores per tick "
                    f"= {x[6]:.2f}x RTT | `{base}` way {mb[2]:.1f} us ({m[2] / mb[2]:.2f}x) | "
                    f"{'met' if m[3] <= 1.5 else '**not met**'} |\n")
PY
echo "raw outputs: $out" >&2
