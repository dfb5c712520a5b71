#!/usr/bin/env bash
# Issue 14, target 2: where the plant's CPU goes, per thread, in a 4-joint lockstep run.
#   bench/plant_threads.sh BUILD_DIR DOMAIN [RT_PRIORITY=0] [SIM_S=120] [OUT_DIR]
# Runs deploy/tools/run_local.sh lockstep SIM_S (plant + 4 agents + designer) and, while the loop
# runs, reads every plant thread's CPU time (/proc/PID/task/TID/stat: user + system) at two
# instants 3 s apart, and the kernel function each thread sleeps in (wchan) 20 times in between.
# A thread is named by where it sleeps most: "receive (recvfrom)" (a Fast DDS UDP receive
# thread), "futex wait" (Fast DDS's event thread, the busy one, or an idle helper thread),
# "sigwait" (jointnet's shutdown thread), "main" (tid = pid: the plant's tick loop), ...
# Prints, per thread, its CPU in µs per tick (the ticks in the window from the plant's own
# realtime factor: ticks = window × 1000 × realtime_factor), and the sum.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:?build dir}; domain=${2:?domain}; prio=${3:-0}; sim=${4:-120}
out=${5:-$(mktemp -d /tmp/jointnet_plant_threads.XXXXXX)}
mkdir -p "$out"
"$here/deploy/tools/run_local.sh" "$build" lockstep "$sim" "$domain" "$prio" >"$out/summary.json" \
  2>"$out/run.err" &
runner=$!
plant=""
for _ in $(seq 1 200); do  # the plant process, once it exists (up to 20 s)
  plant=$(pgrep -f -n "jointnet-plant --mode lockstep --duration $sim --domain $domain" || true)
  [[ -n "$plant" ]] && break
  sleep 0.1
done
[[ -n "$plant" ]] || { echo "no plant process found" >&2; exit 1; }
sleep 2  # discovery, the design, the first ticks
tck=$(getconf CLK_TCK)
snap() {  # snap FILE: "tid user+sys ticks" per thread
  for t in /proc/"$plant"/task/*; do
    echo "$(basename "$t") $(sed 's/.*) //' "$t/stat" | awk '{print $12 + $13}')"
  done >"$1"
}
snap "$out/t0"; t0=$(date +%s.%N)
for _ in $(seq 1 20); do
  for t in /proc/"$plant"/task/*; do echo "$(basename "$t") $(cat "$t/wchan" 2>/dev/null)"; done
  sleep 0.15
done >"$out/wchan"
snap "$out/t1"; t1=$(date +%s.%N)
wait "$runner"
/usr/bin/python3 - "$out" "$plant" "$tck" "$t0" "$t1" <<'PY'
import collections, json, sys
out, pid, tck, t0, t1 = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5])
summary = json.loads(open(f"{out}/summary.json").read().strip().splitlines()[-1])
window = t1 - t0
ticks = window * 1000 * summary["realtime_factor"]
a = {l.split()[0]: int(l.split()[1]) for l in open(f"{out}/t0")}
b = {l.split()[0]: int(l.split()[1]) for l in open(f"{out}/t1")}
where = collections.defaultdict(collections.Counter)
for l in open(f"{out}/wchan"):
    p = l.split()
    where[p[0]][p[1] if len(p) > 1 and p[1] != "0" else "running"] += 1
def name(tid):
    if tid == pid:
        return "main (the tick loop)"
    asleep = [(w, c) for w, c in where[tid].most_common() if w not in ("0", "running")]
    w = asleep[0][0] if asleep else "running"  # wchan 0: running when looked at
    return {"__skb_wait_for_more_packets": "receive (recvfrom)", "do_sigtimedwait": "sigwait",
            "futex_wait_queue": "futex wait", "__futex_wait": "futex wait"}.get(w, w)
print(f"plant pid {pid}: {window:.2f} s window, realtime factor {summary['realtime_factor']:.2f}, "
      f"~{ticks:.0f} ticks, tick p50 {summary['tick_wall_us']['p50']:.1f} µs")
print("| thread | sleeps in (of 20 looks) | CPU µs per tick |")
print("|---|---|---:|")
total = 0.0
for tid in sorted(b, key=lambda t: -(b[t] - a.get(t, b[t]))):
    if tid not in a:
        continue
    us = (b[tid] - a[tid]) / tck / ticks * 1e6
    total += us
    if us <= 0:
        continue
    print(f"| {tid} {name(tid)} | {dict(where[tid].most_common(3))} | {us:.1f} |")
print(f"| **all plant threads** | | **{total:.1f}** |")
PY
echo "raw outputs: $out" >&2
