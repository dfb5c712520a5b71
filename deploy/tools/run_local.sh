#!/usr/bin/env bash
# Runs jointnet-plant against n fresh jointnet-agent processes and a jointnet-designer (fresh
# decentralized design, or a gains file) on one DDS domain, prints the plant's JSON summary, stops
# everything.
#   deploy/tools/run_local.sh BUILD_DIR MODE DURATION_S DOMAIN [RT_PRIORITY] [extra plant flags]
# RT_PRIORITY > 0 runs the plant and the agents under `chrt -f RT_PRIORITY` (root/CAP_SYS_NICE).
# Env: ROBOT (a robot YAML for the plant and the designer; default the compact arm), JOINTS (its
# joint count: the number of agents, default 4), GAINS (a gains file for the designer instead of
# a fresh design), NODE_FLAGS (flags for the plant and every agent, e.g. "--qos-variant
# datasharing"), AGENT_FLAGS (every agent only), PLANT_FLAGS (the plant only).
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
  --require-gains --quiet "${robot[@]}" ${NODE_FLAGS:-} ${PLANT_FLAGS:-} "$@" 2>"$logs/plant.log"
echo "logs: $logs" >&2
