#!/usr/bin/env bash
# Live gain swaps (issues 5 and 14): time from `jointnet swap` to the activation tick, realtime.
#   bench/swap_bench.sh BUILD_DIR DOMAIN [SWAPS=20] [RT_PRIORITY=0] [BASELINE_LEAD=20] [SUMMARY_MD]
# SUMMARY_MD: append the swap rows of the `make bench` summary table to this file.
# Starts 4 jointnet-agents, jointnet-designer (the paper's gains, designed once here; its lead is
# sized per swap from the measured delivery time, the default) and a realtime jointnet-plant
# (1 kHz, per-tick trace), then runs, in the same run and interleaved, SWAPS swaps of each way
# (each alternating between two stable sets: the paper's and a design with --set Q5=5,R=1):
#   cli        separate `jointnet swap --gains FILE` processes (a user typing the command)
#   cli_fixed  the same with `--lead-ticks BASELINE_LEAD --profile jointnet_default` (the issue-5
#              behaviour: the same-run baseline)
#   cli_default_profile  sized lead, `--profile jointnet_default` (the discovery of issue 5: what
#              the jointnet_swap_client profile and the deferred endpoints change)
#   set        separate `jointnet swap --set Q5=2` processes: a redesign in the loop (each one
#              followed by an unmeasured `--gains` swap back to the paper's set)
#   client     one `jointnet swap --repeat SWAPS --alternate-with FILE` process (one participant
#              that stays matched with the designer: a long-lived tool or a gain scheduler)
#   client_fixed  the same with `--lead-ticks BASELINE_LEAD`
# Per swap, all CLOCK_MONOTONIC on this host (the swap_result line, the plant's trace):
#   total       = tick_wake_ns[activation tick] - start   (the issue's figure)
#   design      = loaded_ns - start        (robot load + the design or the gains file + model)
#   participant = participant_ns - checked_ns   (creating the client's DDS participant)
#   pdp         = designer_pdp_ns - participant_ns   (SPDP: the designer's participant found)
#   edp         = max(request_matched_ns, reply_matched_ns) - designer_pdp_ns   (SEDP)
#   local       = send - start         (everything before the request is written)
#   stage       = commit - send        (designer checks, stage on 4 agents, all report staged)
#   lead        = tick_wake_ns[activation tick] - commit   (the lead)
#   lead_ticks  = activation tick - the plant's tick at the commit (from the trace)
# Prints one JSON line (median / p90 / max / min of each, outcomes per way) and SUMMARY lines.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:?build dir}; domain=${2:?domain}; swaps=${3:-20}; prio=${4:-0}; base_lead=${5:-20}
summary_md=${6:-}
rt=(); [[ "$prio" -gt 0 ]] && rt=(chrt -f "$prio")
out=$(mktemp -d /tmp/jointnet_swap_bench.XXXXXX)
robot="$here/models/compact_arm.yaml"
j="$build/deploy/jointnet"
echo "# $(date -u +%FT%TZ) nproc=$(nproc) $(lscpu | grep 'Model name' | sed 's/  */ /g') load: $(cut -d' ' -f1-3 /proc/loadavg) build=$build swaps=$swaps prio=$prio baseline_lead=$base_lead out=$out" >&2
cut -d' ' -f1-3 /proc/loadavg >"$out/load_start"
"$j" design --robot "$robot" --gains-out "$out/a.yaml" >/dev/null
# The second set: designed by `jointnet swap --set` itself (it writes --gains-out before it looks
# for a designer node; none is running yet, so it then fails to discover one: expected).
"$j" swap --robot "$robot" --set Q5=5,R=1 --gains-out "$out/b.yaml" --domain "$domain" \
  --discovery-timeout-ms 100 >/dev/null 2>&1 || true
test -s "$out/b.yaml"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM -- "-$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT
for i in 1 2 3 4; do
  setsid "${rt[@]}" "$build/agents/jointnet-agent" --joint "$i" --domain "$domain" --quiet 2>"$out/agent$i.log" &
  pids+=($!)
done
setsid "$build/designer/jointnet-designer" --robot "$robot" --gains "$out/a.yaml" --domain "$domain" \
  2>"$out/designer.log" &
pids+=($!)
# Each round: cli, cli_fixed, set (+ its swap back); then the two clients.
duration=600  # ended by a signal once the swaps are done
setsid "${rt[@]}" "$build/plant/jointnet-plant" --robot "$robot" --mode realtime --duration "$duration" \
  --domain "$domain" --require-gains --trace "$out/trace.csv" --quiet >"$out/plant.json" 2>"$out/plant.log" &
plant=$!
pids+=($plant)
sleep 4  # discovery and the plant's first ticks (the swaps below need a running loop)
swap() {  # swap WAY ARGS...: one one-shot swap, its swap_result line appended to WAY.txt
  local way=$1; shift
  "$j" swap --robot "$robot" --domain "$domain" --quiet "$@" >>"$out/$way.txt" 2>>"$out/$way.err" || \
    echo "swap failed (exit $?): $*" >>"$out/$way.err"
  # 0.5-0.6 s, drawn: a fixed pause locks each way's start to one phase of the designer's
  # periodic announcement (every 50 ms, which the one-shot client waits for), and its median to
  # that phase's wait instead of the average one.
  sleep "0.$((500 + RANDOM % 100))"
}
for s in $(seq 1 "$swaps"); do
  set_file="$out/b.yaml"; (( s % 2 == 0 )) && set_file="$out/a.yaml"
  swap cli --gains "$set_file"
  other="$out/b.yaml"; [[ "$set_file" == "$out/b.yaml" ]] && other="$out/a.yaml"
  swap cli_fixed --gains "$other" --lead-ticks "$base_lead" --profile jointnet_default
  swap cli_default_profile --gains "$set_file" --profile jointnet_default
  swap set --set Q5=2
  swap back --gains "$out/a.yaml"
done
for way in client client_fixed; do
  extra=(); [[ "$way" == client_fixed ]] && extra=(--lead-ticks "$base_lead")
  "$j" swap --robot "$robot" --gains "$out/b.yaml" --alternate-with "$out/a.yaml" --repeat "$swaps" \
    --interval-ms 300 --domain "$domain" --quiet ${extra[@]+"${extra[@]}"} >"$out/$way.txt" 2>"$out/$way.err" || \
    echo "repeated swaps failed (exit $?)" >>"$out/$way.err"
done
cut -d' ' -f1-3 /proc/loadavg >"$out/load_end"
kill -TERM -- "-$plant" 2>/dev/null || true  # the plant ends its run early: trace and summary
wait "$plant" || true
/usr/bin/python3 "$here/bench/swap_analysis.py" "$out" "$swaps" ${summary_md:+"--markdown=$summary_md"}
