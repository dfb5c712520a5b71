#!/usr/bin/env bash
# `make bench`: every benchmark of bench/RESULTS.md in one go, with the commands recorded there.
#   bench/run_all.sh BUILD_DIR [RT_PRIORITY] [OUT_DIR]
# RT_PRIORITY: SCHED_FIFO priority for the realtime runs (default 50 as root, else 0 = none).
# Each benchmark's output goes to OUT_DIR/<name>.txt (default BUILD_DIR/bench-results); a failed
# benchmark is reported and the others still run; the exit code is the number that failed.
# Takes about 35 minutes (the latency table alone is 6 x 60 s plus its floors). Run it on a quiet
# machine and quote the load it prints.
set -uo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:?usage: bench/run_all.sh BUILD_DIR [RT_PRIORITY] [OUT_DIR]}" && pwd)
default_prio=0; [[ $(id -u) -eq 0 ]] && default_prio=50
prio=${2:-$default_prio}
out=${3:-$build/bench-results}
mkdir -p "$out"
failed=0
step() {  # step NAME COMMAND...
  local name=$1; shift
  echo "== $name ($(date -u +%FT%TZ), load $(cut -d' ' -f1-3 /proc/loadavg)): $*"
  if "$@" >"$out/$name.txt" 2>&1; then
    tail -n 12 "$out/$name.txt"
  else
    echo "   FAILED (exit $?): see $out/$name.txt"; tail -n 5 "$out/$name.txt"; failed=$((failed + 1))
  fi
}
echo "# $(nproc) cores, $(lscpu | grep 'Model name' | sed 's/  */ /g'), SCHED_FIFO priority $prio, results in $out"
step plant "$build/bench/plant_bench" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
  --benchmark_out="$out/plant.json" --benchmark_out_format=json
python3 "$here/bench/plant_summary.py" "$out/plant.json" --header >"$out/summary.md" || failed=$((failed + 1))
step designer "$build/bench/designer_bench" --benchmark_filter='BM_Arm|BM_Chain(Lmi|Dare)/(2|4|8)/' \
  --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
step runtime bash "$here/bench/runtime_bench.sh" "$build" 150 "$prio" 20 60
step lockstep env SUMMARY_MD="$out/summary.md" bash "$here/bench/lockstep_bench.sh" "$build" 180 5 "$prio" 5 \
  "$out/lockstep"
step experiment bash "$here/bench/experiment_bench.sh" "$build" 184 3 "$out/experiment" "$out/summary.md"
step scaling env SUMMARY_MD="$out/summary.md" bash "$here/bench/scaling_bench.sh" "$build" 186 \
  "1 2 4 7 16 32" "$prio" 3 10 "$out/scaling"
step swap bash "$here/bench/swap_bench.sh" "$build" 155 20 0 20 "$out/summary.md"
step latency env SUMMARY_MD="$out/summary.md" bash "$here/bench/latency_bench.sh" "$build" 160 60 "$prio" \
  "$out/latency"
step delay bash "$here/bench/delay_bench.sh" "$build" 170 "$prio" "$out/delay"
fastdds shm clean >/dev/null 2>&1 || true
cat "$out/summary.md" 2>/dev/null
echo "== done: $failed benchmark(s) failed; outputs in $out (summary: $out/summary.md)"
exit "$failed"
