#!/usr/bin/python3
"""Plots a `jointnet bench delay` output folder: (top) the predicted spectral radius of the loop
against the loop delay with the predicted critical delay, and the measured points (effective delay,
stable filled / unstable hollow); (bottom) joint 2's link position after the step, measured (solid)
and predicted by the linear model at the same delay (dashed), per delay. Writes delay_sweep.png.
Usage: plot_delay.py SWEEP_DIR"""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

JOINT = 2
SETTLE_S = 2.0


def read_q(trace_path, joint):
    with open(trace_path) as f:
        reader = csv.reader(f)
        header = next(reader)
        col = {h: i for i, h in enumerate(header)}
        t, q = [], []
        for r in reader:
            t.append(float(r[col["t"]]))
            q.append(float(r[col["q%d" % joint]]))
    return np.array(t), np.array(q)


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    out = sys.argv[1]
    with open(os.path.join(out, "delay_sweep.json")) as f:
        s = json.load(f)
    T = s["period_s"]
    pm = s["predicted_margin"]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 8))
    curve = s["predicted_radius_by_delay"]
    d = np.array([c["delay_samples"] for c in curve]) * T * 1e3
    rho = np.array([c["spectral_radius"] for c in curve])
    ax1.plot(d, rho, "k.-", label="predicted spectral radius (linear model, d samples)")
    ax1.axhline(1.0, color="gray", lw=0.8)
    if pm.get("critical_delay_s") is not None:
        ax1.axvline(pm["critical_delay_s"] * 1e3, color="C3", ls="--",
                    label="predicted critical delay %.2f ms (margin %d samples)"
                    % (pm["critical_delay_s"] * 1e3, pm["margin_samples"]))
    for p in s["points"]:
        m = p["measured"]
        eff = m.get("effective_delay_s")
        if eff is None:
            continue
        y = np.interp(eff * 1e3, d, rho)  # on the predicted curve, at the effective delay
        ax1.plot(eff * 1e3, y, "o", color="C0" if m["stable"] else "C3",
                 mfc="C0" if m["stable"] else "none", ms=8)
    ax1.plot([], [], "o", color="C0", label="measured: stable (at its effective delay)")
    ax1.plot([], [], "o", color="C3", mfc="none", label="measured: unstable")
    ax1.set_xlabel("loop delay (ms)")
    ax1.set_ylabel("spectral radius")
    ax1.set_title("Delay margin: predicted vs measured (%s)" % s["robot"])
    ax1.legend(fontsize=8)
    ax1.grid(alpha=0.3)

    for i, p in enumerate(s["points"]):
        m = p["measured"]
        tr = m.get("trace")
        if not tr or not os.path.exists(tr):
            continue
        t, q = read_q(tr, JOINT)
        sel = t >= SETTLE_S
        color = "C%d" % (i % 10)
        ax2.plot(t[sel] - SETTLE_S, q[sel], color=color,
                 label="%.1f ms injected (%s)" % (p["injected_delay_ms"],
                                                  "stable" if m["stable"] else "unstable"))
        pr = p.get("predicted")
        if pr and pr.get("stable"):
            qp = np.array(pr["joints"][JOINT - 1]["q_every_10ms"], dtype=float)
            tp = np.arange(len(qp)) * 0.01
            ax2.plot(tp, qp + q[sel][0], color=color, ls="--", lw=0.8)
    ax2.axhline(s["amplitude_rad"], color="gray", lw=0.8)
    ax2.set_xlabel("time after the step (s)")
    ax2.set_ylabel("q%d (rad)" % JOINT)
    ax2.set_title("Joint %d step response: measured (solid), linear model at the same delay (dashed)" % JOINT)
    ax2.set_ylim(-0.5 * s["amplitude_rad"], 2.0 * s["amplitude_rad"])
    ax2.legend(fontsize=7, ncol=2)
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "delay_sweep.png"), dpi=110)
    print("wrote", os.path.join(out, "delay_sweep.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
