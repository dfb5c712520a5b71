#!/usr/bin/env bash
# Issue 14, target 6: how the loop's cost grows with the number of agents. For each n of NS
# (synthetic chains `chain:n`, one agent process per joint, the plant and the designer):
#  - the design (`jointnet design`: the paper's LMI up to 8 joints, structured-H2 above, where the
#    LMI is infeasible), its wall time, and its gains file;
#  - lockstep, SHORT_S and 3 × SHORT_S seconds: the tick p50, the CPU per tick of every process
#    (long minus short) and of the plant and the agents apart (run_local.sh's CPU_OUT), the
#    plant's CVODE time per sample (physics_per_tick_us p50);
#  - realtime at 1 kHz for REALTIME_S seconds: missed commands (% of ticks × joints), loop p99.
# Once per sweep, the ping-pong floor (RTT p50 and CPU per round trip). The goal line is
# n / cores × RTT. Prints a Markdown table and writes OUT_DIR/scaling.png and scaling.json.
#   bench/scaling_bench.sh BUILD_DIR DOMAIN [NS] [RT_PRIORITY] [SHORT_S] [REALTIME_S] [OUT_DIR]
# NS default "1 2 4 7 16 32"; RT_PRIORITY > 0: SCHED_FIFO for ping-pong, plant and agents (root).
# Uses domains DOMAIN..DOMAIN+3. Needs python3-matplotlib for the plot (skipped, said, without).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:?build dir}; domain=${2:?domain}; ns=${3:-1 2 4 7 16 32}; prio=${4:-0}; short=${5:-3}
rt_s=${6:-10}; out=${7:-$(mktemp -d /tmp/jointnet_scaling_bench.XXXXXX)}
mkdir -p "$out"
rt=(); [[ "$prio" -gt 0 ]] && rt=(chrt -f "$prio")
echo "# $(date -u +%FT%TZ) nproc=$(nproc) $(lscpu | grep 'Model name' | sed 's/  */ /g') build=$build" \
  "prio=$prio ns=[$ns] short=${short}s realtime=${rt_s}s load $(cut -d' ' -f1-3 /proc/loadavg) out=$out" >&2
for c in 1000 5000; do
  /usr/bin/time -f "%U %S" -o "$out/pingpong$c.cpu" "${rt[@]}" "$build/deploy/jointnet-pingpong" \
    --role both --domain "$domain" --count "$c" --warmup 500 --quiet --json "$out/pingpong$c.json" >/dev/null
done
for n in $ns; do
  method=lmi; [[ "$n" -gt 8 ]] && method=structured-h2
  echo "## n=$n ($method) load $(cut -d' ' -f1-3 /proc/loadavg)" >&2
  start=$(date +%s.%N)
  "$build/deploy/jointnet" design --robot "chain:$n" --method "$method" --gains-out "$out/gains$n.yaml" \
    --json "$out/design$n.json" >"$out/design$n.txt" 2>&1
  echo "$start $(date +%s.%N)" >"$out/design$n.time"
  robot=$(ls "${TMPDIR:-/tmp}/jointnet-chains-$(id -u)/chain_$n.yaml")
  for part in short long; do
    s=$short; [[ $part == long ]] && s=$((3 * short))
    CPU_OUT=$out/lock$n.$part.roles ROBOT=$robot JOINTS=$n GAINS=$out/gains$n.yaml \
      /usr/bin/time -f "%U %S" -o "$out/lock$n.$part.cpu" \
      "$here/deploy/tools/run_local.sh" "$build" lockstep "$s" $((domain + 1)) "$prio" \
      --lockstep-timeout-ms 20000 --discovery-timeout-ms 60000 >"$out/lock$n.$part.json" 2>"$out/lock$n.$part.err"
  done
  ROBOT=$robot JOINTS=$n GAINS=$out/gains$n.yaml "$here/deploy/tools/run_local.sh" "$build" realtime \
    "$rt_s" $((domain + 2)) "$prio" --discovery-timeout-ms 60000 >"$out/rt$n.json" 2>"$out/rt$n.err" ||
    echo "realtime n=$n: the plant exited non-zero (see $out/rt$n.err)" >&2
  fastdds shm clean >/dev/null 2>&1 || true
done
/usr/bin/python3 "$here/bench/scaling_summary.py" "$out" "$(nproc)" $ns
echo "raw outputs: $out" >&2
