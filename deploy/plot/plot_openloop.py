#!/usr/bin/python3
"""Plots a `jointnet simulate` CSV: link and motor positions (true and measured) per joint, and
the applied voltage under them. Usage: plot_openloop.py IN.csv OUT.png"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main() -> int:
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    src, dst = sys.argv[1], sys.argv[2]
    with open(src) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(src, delimiter=",", skiprows=1, ndmin=2)
    col = {name: i for i, name in enumerate(header)}
    n = sum(1 for h in header if h.startswith("q") and h[1:].isdigit())
    t = data[:, col["t"]]
    fig, axes = plt.subplots(2, n, figsize=(4 * n, 6), sharex=True, squeeze=False)
    for j in range(1, n + 1):
        ax = axes[0][j - 1]
        ax.plot(t, data[:, col[f"q{j}"]], label="link q (true)")
        ax.plot(t, data[:, col[f"m_q{j}"]], ".", ms=1, label="link q (encoder)")
        ax.plot(t, data[:, col[f"th{j}"]], label="motor θ (true)")
        ax.set_title(f"joint {j}")
        ax.set_ylabel("rad")
        ax.grid(True)
        if j == 1:
            ax.legend(fontsize=7)
        ax = axes[1][j - 1]
        ax.plot(t, data[:, col[f"u{j}"]], color="tab:red")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("voltage (V)")
        ax.grid(True)
    fig.suptitle("jointnet open-loop simulation (CVODE, nonlinear elastic arm)")
    fig.tight_layout()
    fig.savefig(dst, dpi=90)
    print(f"wrote {dst}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
