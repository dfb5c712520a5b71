#!/usr/bin/python3
"""Plots of `jointnet bench latency` (run with /usr/bin/python3: numpy + matplotlib from Debian).

  plot_latency.py --json OUT/latency.json --trace OUT/phases/<phase>.trace.csv --out OUT

writes OUT/latency_hist.png (histograms of the three hops and the loop, all joints pooled, with
the same-run ping-pong RTT p50 as the floor), OUT/latency_time.png (loop latency of every joint
over the run, and the tick start lateness) and OUT/tick_jitter.png (histogram of the plant's
tick period). Reads only the columns it needs from the trace (the plant's per-tick CSV).
"""
import argparse
import csv
import json
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read_columns(path, wanted):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        index = {name: i for i, name in enumerate(header)}
        missing = [w for w in wanted if w not in index]
        if missing:
            sys.exit(f"{path}: no column(s) {', '.join(missing)} (not a realtime trace?)")
        cols = [index[w] for w in wanted]
        rows = [[int(float(r[c])) for c in cols] for r in reader if r]
    return {w: np.array([row[i] for row in rows], dtype=np.int64) for i, w in enumerate(wanted)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", required=True)
    ap.add_argument("--trace", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    with open(a.json) as f:
        r = json.load(f)
    n = r["analysis"]["joints"]
    names = ["tick", "tick_ideal_ns", "tick_wake_ns"]
    for g in ("state_pub_ns", "agent_rx_ns", "agent_tx_ns", "plant_rx_ns"):
        names += [f"{g}{i}" for i in range(1, n + 1)]
    c = read_columns(a.trace, names)
    floor = r["pingpong"]["rtt_us"].get("p50")
    title = (f"{r['transport']}, {r['reliability']} (profile {r['profile']}, variant {r['qos_variant']}), "
             f"{r['duration_s']:g} s at 1 kHz")

    hops = {"plant -> agent": [], "agent compute": [], "agent -> plant": [], "loop": []}
    per_joint_loop = []
    for i in range(1, n + 1):
        sp, ar, ap_, pr = (c[f"{g}{i}"] for g in ("state_pub_ns", "agent_rx_ns", "agent_tx_ns", "plant_rx_ns"))
        ok = (sp > 0) & (ar > 0) & (ap_ > 0) & (pr > 0)
        hops["plant -> agent"].append((ar - sp)[ok] * 1e-3)
        hops["agent compute"].append((ap_ - ar)[ok] * 1e-3)
        hops["agent -> plant"].append((pr - ap_)[ok] * 1e-3)
        hops["loop"].append((pr - sp)[ok] * 1e-3)
        loop = np.full(len(sp), np.nan)
        loop[ok] = (pr - sp)[ok] * 1e-3
        per_joint_loop.append(loop)

    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    for ax, (name, parts) in zip(axes.flat, hops.items()):
        v = np.concatenate(parts) if parts else np.array([])
        if v.size:
            hi = np.percentile(v, 99.9)
            ax.hist(np.clip(v, None, hi), bins=120, color="tab:blue", alpha=0.8)
            ax.axvline(np.percentile(v, 50), color="k", lw=1, label=f"p50 {np.percentile(v, 50):.1f} us")
            ax.axvline(np.percentile(v, 99), color="tab:red", lw=1, ls="--", label=f"p99 {np.percentile(v, 99):.1f} us")
            if name == "loop" and floor:
                ax.axvline(floor, color="tab:green", lw=1.5, label=f"ping-pong p50 {floor:.1f} us")
        ax.set_yscale("log")
        ax.set_title(name)
        ax.set_xlabel("latency (us; clipped at p99.9)")
        ax.legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(f"{a.out}/latency_hist.png", dpi=110)
    plt.close(fig)

    t = (c["tick"] - c["tick"][0]) * r["analysis"]["period_s"]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(11, 7), sharex=True)
    for i, loop in enumerate(per_joint_loop, start=1):
        ax1.plot(t, loop, ".", ms=1, label=f"joint {i}")
    if floor:
        ax1.axhline(floor, color="k", lw=1, ls="--", label="ping-pong p50")
    ax1.axhline(r["analysis"]["period_s"] * 1e6, color="tab:red", lw=1, label="period T")
    ax1.set_yscale("log")
    ax1.set_ylabel("loop latency (us)")
    ax1.legend(fontsize=8, markerscale=8, ncol=3)
    ax1.set_title(title, fontsize=10)
    late = (c["tick_wake_ns"] - c["tick_ideal_ns"]) * 1e-3
    ax2.plot(t, late, ".", ms=1, color="tab:purple")
    ax2.set_yscale("symlog", linthresh=10)
    ax2.set_ylabel("tick start lateness (us)")
    ax2.set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(f"{a.out}/latency_time.png", dpi=110)
    plt.close(fig)

    period = np.diff(c["tick_wake_ns"]) * 1e-3
    fig, ax = plt.subplots(figsize=(8, 4))
    if period.size:
        lo, hi = np.percentile(period, 0.05), np.percentile(period, 99.95)
        ax.hist(np.clip(period, lo, hi), bins=150, color="tab:orange")
        ax.set_yscale("log")
    ax.set_xlabel("tick period, wake(k) - wake(k-1) (us; clipped at p0.05/p99.95)")
    ax.set_title(f"tick period: mean {r['analysis']['tick']['period_mean_us']:.2f} us, "
                 f"stddev {r['analysis']['tick']['period_stddev_us']:.2f} us", fontsize=10)
    fig.tight_layout()
    fig.savefig(f"{a.out}/tick_jitter.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
