#!/usr/bin/env bash
# The issue-6 delay sweep benchmark: `jointnet bench delay` over the issue's delays plus the
# refinement around the predicted margin, with the machine line that bench/RESULTS.md wants.
#   bench/delay_bench.sh BUILD_DIR DOMAIN [RT_PRIORITY] [OUT_DIR] [DELAYS] [EXTRA ARGS...]
# e.g. EXTRA ARGS = --ideal-sensors (the loop without sensor models), --jitter 0.5ms.
# RT_PRIORITY > 0: plant and agents under SCHED_FIFO (root). Prints the markdown table; the JSON,
# table, PNG and every run's outputs stay in OUT_DIR (default a temp folder).
set -euo pipefail
build=${1:?build dir}; domain=${2:?domain}; prio=${3:-0}
out=${4:-$(mktemp -d /tmp/jointnet_delay_bench.XXXXXX)}; delays=${5:-0,1,2,5,10,20ms}
shift $(( $# < 5 ? $# : 5 ))
echo "# $(date -u +%FT%TZ) nproc=$(nproc) $(lscpu | grep 'Model name' | sed 's/  */ /g') load: $(cut -d' ' -f1-3 /proc/loadavg) build=$build prio=$prio out=$out" >&2
rt=(); [[ "$prio" -gt 0 ]] && rt=(--rt-priority "$prio")
"$build/deploy/jointnet" bench delay --delays "$delays" --domain "$domain" --out "$out" "${rt[@]}" "$@"
fastdds shm clean >/dev/null 2>&1 || true
