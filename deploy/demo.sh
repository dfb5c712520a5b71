#!/usr/bin/env bash
# The main job behind `make demo`. Usage: deploy/demo.sh path/to/jointnet OUT_DIR
#
# The distributed runtime (issue 4) is not there yet, so for now the demo is the open-loop
# plant: it prints the model at home, designs the gains if the designer is built, runs a 5 s
# open-loop chirp around the holding voltage on the nonlinear CVODE plant, and plots it.
set -euo pipefail
jointnet=${1:?usage: demo.sh JOINTNET OUT_DIR}
out=${2:?usage: demo.sh JOINTNET OUT_DIR}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"

echo "== jointnet demo: open-loop simulation (the distributed closed loop is not built yet) =="
"$jointnet" model --export-linear "$out/linear_model.json"
echo
if "$jointnet" design --help >/dev/null 2>&1 && ! "$jointnet" design --help 2>&1 | grep -q 'not built yet'; then
  echo "== decentralized LMI-LQR design (paper Table I) =="
  "$jointnet" design --json "$out/design.json" || echo "(design failed: see above)"
  echo
fi
echo "== open-loop run: 5 s, holding voltage + 1 V chirp 0.1-5 Hz on every joint =="
"$jointnet" simulate --signal chirp --duration 5 --out "$out/openloop.csv"
if /usr/bin/python3 -c 'import matplotlib' 2>/dev/null; then
  /usr/bin/python3 "$here/plot/plot_openloop.py" "$out/openloop.csv" "$out/openloop.png"
else
  echo "(python3-matplotlib missing: no plot)"
fi
echo
echo "demo outputs in $out/: linear_model.json, openloop.csv, openloop.png"
