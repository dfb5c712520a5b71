#!/usr/bin/env bash
# Runs jointnet-plant against n fresh jointnet-agent processes and a jointnet-designer (fresh
# decentralized design, or a gains file) on one DDS domain, prints the plant's JSON summary, stops
# everything.
#   deploy/tools/run_local.sh BUILD_DIR MODE DURATION_S DOMAIN [RT_PRIORITY] [extra plant flags]
# RT_PRIORITY > 0 runs the plant and the agents under `chrt -f RT_PRIORITY` (root/CAP_SYS_NICE).
# Env: ROBOT (a robot YAML for the plant and the designer; default the compact arm), JOINTS (its
# joint count: the number of agents, default 4), GAINS (a gains file for the designer instead of
# a fresh design), NODE_FLAGS (flags for the plant and every agent, e.g. "--qos-variant
# datasharing"), AGENT_FLAGS (every agent only), PLANT_FLAGS (the plant only), CPU_OUT (a file:
# one line "ROLE USER_S SYSTEM_S" per process, the CPU time each used: the plant's at its exit, the
# agents' and the designer's read from /proc just before they are stopped).
set -euo pipefail
build=${1:?build dir}; mode=${2:?lockstep|realtime}; duration=${3:?seconds}; domain=${4:?domain}
prio=${5:-0}; shift $(( $# < 5 ? $# : 5 ))
rt=(); [[ "$prio" -gt 0 ]] && rt=(chrt -f "$prio")
robot=(); [[ -n "${ROBOT:-}" ]] && robot=(--robot "$ROBOT")
gains=(); [[ -n "${GAINS:-}" ]] && gains=(--gains "$GAINS")
joints=${JOINTS:-4}
logs=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true;
            fastdds shm clean >/dev/null 2>&1 || true; }
trap cleanup EXIT
for i in $(seq 1 "$joints"); do
  "${rt[@]}" "$build/agents/jointnet-agent" --joint "$i" --domain "$domain" --quiet ${NODE_FLAGS:-} ${AGENT_FLAGS:-} 2>"$logs/agent$i.log" &
  pids+=($!)
done
"$build/designer/jointnet-designer" --domain "$domain" --quiet "${robot[@]}" "${gains[@]}" 2>"$logs/designer.log" &
pids+=($!)
"${rt[@]}" "$build/plant/jointnet-plant" --mode "$mode" --duration "$duration" --domain "$domain" \
  --require-gains --quiet "${robot[@]}" ${NODE_FLAGS:-} ${PLANT_FLAGS:-} "$@" 2>"$logs/plant.log" &
plant=$!
pids+=("$plant")
wait "$plant"
if [[ -n "${CPU_OUT:-}" ]]; then
  tck=$(getconf CLK_TCK)
  # The plant has ended: its CPU time is this shell's children's, the second line of `times`
  # ("XmY.YYYs" per field; the other children so far are a few short commands). `times` runs in
  # this shell, not in a pipeline's subshell, which has no children.
  times >"$logs/times"
  {
    tail -n 1 "$logs/times" | awk '{ for (i = 1; i <= 2; ++i) { split($i, ms, "m"); sub("s", "", ms[2]);
      v[i] = ms[1] * 60 + ms[2] } printf "plant %.3f %.3f\n", v[1], v[2] }'
    for i in $(seq 1 "$joints"); do
      sed 's/.*) //' "/proc/${pids[$((i - 1))]}/stat" |
        awk -v r="agent$i" -v t="$tck" '{ printf "%s %.3f %.3f\n", r, $12 / t, $13 / t }'
    done
    sed 's/.*) //' "/proc/${pids[$joints]}/stat" |
      awk -v t="$tck" '{ printf "designer %.3f %.3f\n", $12 / t, $13 / t }'
  } >"$CPU_OUT"
fi
echo "logs: $logs" >&2
