#!/usr/bin/env bash
# The main job behind `make demo`. Usage: deploy/demo.sh path/to/jointnet OUT_DIR
#
# Runs the paper's experiment (section IV-C) on the distributed system: per phase, the CVODE
# plant, one agent process per joint and the designer, talking only over Fast DDS on this host,
# in realtime at 1 kHz. As root it runs the plant and agents under SCHED_FIFO (chrt) so that a
# busy 2-core machine still holds 1 kHz. Outputs (summary.json, trace.csv, plots, report.md) land
# in OUT_DIR.
set -euo pipefail
jointnet=${1:?usage: demo.sh JOINTNET OUT_DIR}
out=${2:?usage: demo.sh JOINTNET OUT_DIR}
rt=()
if [ "$(id -u)" -eq 0 ] && command -v chrt >/dev/null; then rt=(--rt-priority 50); fi

echo "== jointnet demo: the paper's step and sine experiments, realtime, 1 process per joint =="
"$jointnet" model | head -6
echo
"$jointnet" design --json "$out/design.json" 2>/dev/null | sed -n '1,12p' || true
echo
rm -rf "$out/run"
"$jointnet" run --mode realtime --experiment paper --out "$out/run" "${rt[@]}"
echo
echo "open $out/run/report.md (summary table and plots); every figure is in $out/run/summary.json"
