#!/usr/bin/python3
"""Plots a `jointnet run` output folder in the style of the paper's Figs. 3-10: for every analysed
joint of every phase, the reference and the link position over time (motor position dashed), and
the voltage under it (sine tracking: the phase lag marked between a reference peak and the
link's). Writes <phase>_j<i>.png into the folder, and for a realtime run latency_hist.png (the
per-hop and loop latency histograms of every phase's trace, phases/*.trace.csv).
Usage: plot_run.py RUN_DIR [--start-when FILE]
--start-when FILE: wait (after the imports) until FILE exists; `jointnet run` starts the script
with the run, so that python's and matplotlib's start-up overlaps the run, and creates FILE when
summary.json and trace.csv are written."""
import csv
import glob
import io
import json
import os
import re
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main() -> int:
    args = sys.argv[1:]
    if len(args) == 3 and args[1] == "--start-when":
        if not wait_for_file(args[2]):
            return 3
        args = args[:1]
    if len(args) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    run = args[0]
    with open(os.path.join(run, "summary.json")) as f:
        summary = json.load(f)
    header, phases, data = read_trace(os.path.join(run, "trace.csv"))
    c = {h: i - 1 for i, h in enumerate(header) if i > 0}
    # Which joint is analysed in which phase: from the summary.
    wanted = []
    for j in summary["joints"]:
        for kind in ("step", "sine"):
            if kind in j:
                wanted.append((j[kind]["phase"], j["joint"], kind, j[kind]))
    # jointnet run --swap-at (issue 5): a vertical line at the swap on every plot.
    swap = summary.get("swap")
    swap_t = swap["at_s"] if swap else None
    swap_label = None
    if swap:
        swap_label = "gains swap" + ("" if swap.get("bumpless", True) else " (not bumpless)")
    # jointnet run --on-fault continue (issue 12): the ticks a joint's drive went safe and resumed.
    faults = summary.get("faults", [])
    period = summary["sim_s"] / summary["ticks"] if summary.get("ticks") else 0.001
    # Two processes (fork) draw the figures: they are independent, and drawing them is most of
    # the script's time, which is part of a run's end-to-end time (issue 14).
    pid = os.fork() if len(wanted) > 1 and (os.cpu_count() or 1) > 1 else -1
    mine = wanted if pid < 0 else [w for i, w in enumerate(wanted) if (i % 2 == 0) == (pid > 0)]
    # One figure per drawing process, redrawn for every plot: its axes, ticks and lines are made
    # once (a new figure per plot: the paper run's 8 plots took 1.15 s in one process's profile,
    # 0.81 s so; issue 14). What one plot adds (markers, legend) is removed after it is saved.
    figure = None
    deg = 180.0 / np.pi
    for phase, joint, kind, fig_stats in mine:
        sel = phases == phase
        if not sel.any():
            continue
        t = data[sel, c["t"]]
        t = t - t[0]
        if figure is None:
            figure = RunFigure()
        fig, ax1, ax2 = figure.fresh()
        figure.reference.set_data(t, data[sel, c[f"r{joint}"]] * deg)
        figure.link.set_data(t, data[sel, c[f"q{joint}"]] * deg)
        figure.motor.set_data(t, data[sel, c[f"th{joint}"]] * deg)
        figure.voltage.set_data(t, data[sel, c[f"u{joint}"]])
        ax1.legend(loc="best", fontsize=8)
        if kind == "step":
            title = (f"joint {joint}: step response — overshoot {fig_stats['overshoot_pct'] or 0:.1f}%, "
                     f"settling {fig_stats['settling_time_s'] or float('nan'):.2f} s")
        else:
            title = (f"joint {joint}: {fig_stats.get('signal', 'sine')} 1 Hz — gain {fig_stats['gain_db']:.2f} dB, "
                     f"phase {fig_stats['phase_deg']:.1f}°")
        if fig_stats.get("faulted"):
            title += " — FAULTED (its agent ended; not judged)"
        ax1.set_title(title, fontsize=10, y=1.0)  # y given: no automatic placement (its cost)
        if kind == "sine":
            mark_phase_lag(ax1, t, data[sel, c[f"r{joint}"]] * deg, fig_stats)
        if swap_t is not None:
            for ax in (ax1, ax2):
                ax.axvline(swap_t, color="m", lw=1, ls="-.", label=swap_label if ax is ax1 else None)
            ax1.legend(loc="best", fontsize=8)
        for f in faults:
            if f["phase"] != phase:
                continue
            for key, color, what in (("safe_tick", "orange", "safe law"), ("resumed_tick", "c", "resumed")):
                if f.get(key) is None:
                    continue
                label = f"joint {f['joint']} drive: {what}"
                for ax in (ax1, ax2):
                    ax.axvline(f[key] * period, color=color, lw=1, ls="--", label=label if ax is ax1 else None)
            ax1.legend(loc="best", fontsize=8)
        for ax in (ax1, ax2):
            ax.relim()
            ax.autoscale_view()
        fig.suptitle(f"jointnet {summary['experiment']} ({summary['mode']}), phase {phase}", fontsize=9)
        fig.savefig(os.path.join(run, f"{phase}_j{joint}.png"), dpi=85)
    if pid == 0:
        os._exit(0)
    if pid > 0 and os.waitpid(pid, 0)[1] != 0:
        print("plot_run.py: the second drawing process failed", file=sys.stderr)
        return 1
    written = sum(os.path.exists(os.path.join(run, f"{w[0]}_j{w[1]}.png")) for w in wanted)
    if summary.get("mode") == "realtime" and plot_latency_histograms(run, summary):
        written += 1
    print(f"wrote {written} plots into {run}")
    return 0


class RunFigure:
    """The figure of one phase's joint: angles over time above, the voltage under them. fresh()
    readies it for the next plot: it removes what the last one added to the four lines."""

    def __init__(self):
        self.fig, (self.ax1, self.ax2) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True,
                                                      gridspec_kw={"height_ratios": [2, 1]})
        self.reference, = self.ax1.plot([], [], "k--", lw=1, label="reference")
        self.link, = self.ax1.plot([], [], "b", lw=1.4, label="link position")
        self.motor, = self.ax1.plot([], [], "g:", lw=1, label="motor position")
        self.voltage, = self.ax2.plot([], [], "r", lw=1)
        self.ax1.set_ylabel("angle (deg)")
        self.ax1.grid(True, alpha=0.4)
        self.ax2.set_ylabel("voltage (V)")
        self.ax2.set_xlabel("time (s)")
        self.ax2.grid(True, alpha=0.4)
        # Fixed margins instead of tight_layout(), which laid every figure out twice (a third of
        # the script's time, part of a run's end to end, issue 14); tight_layout chose left
        # 0.089-0.111 and hspace 0.097-0.12 for the paper's plots.
        self.fig.subplots_adjust(left=0.12, right=0.979, top=0.887, bottom=0.106, hspace=0.13)
        self.keep = {id(a) for a in (self.reference, self.link, self.motor, self.voltage)}

    def fresh(self):
        for ax in (self.ax1, self.ax2):
            if ax.get_legend() is not None:
                ax.get_legend().remove()
            for artist in list(ax.lines) + list(ax.texts) + list(ax.patches) + list(ax.collections):
                if id(artist) not in self.keep:
                    artist.remove()
        return self.fig, self.ax1, self.ax2


def wait_for_file(path):
    """Waits until `path` exists: True; False if the process that started us has gone."""
    parent = os.getppid()
    while not os.path.exists(path):
        if os.getppid() != parent:
            print(f"plot_run.py: the run ended before {path} was written", file=sys.stderr)
            return False
        time.sleep(0.005)
    return True


def read_trace(path):
    """trace.csv as (header, the phase of every row, the numeric columns as a float array; an
    empty cell is NaN). numpy's C parser: a paper run's 31 000 rows in ~0.1 s (the csv module and
    float() per cell took 0.3 s, part of every run's end-to-end time, issue 14)."""
    with open(path) as f:
        header = f.readline().rstrip("\r\n").split(",")
        text = f.read()
    lines = text.splitlines()
    phases = np.array([line.split(",", 1)[0] for line in lines])
    if ",," in text or ",\n" in text or text.endswith(","):  # empty cells (a column some phase lacks)
        text = re.sub(r",(?=,|$)", ",nan", text, flags=re.MULTILINE)
    data = np.loadtxt(io.StringIO(text), delimiter=",", usecols=range(1, len(header)), ndmin=2)
    if data.shape[0] != len(lines):
        raise ValueError(f"{path}: {len(lines)} rows but {data.shape[0]} parsed")
    return header, phases, data


def mark_phase_lag(ax, t, r_deg, stats):
    """Marks the sine's phase lag: from the reference's last full-period peak to the same peak
    delayed by the lag the summary measured (the link's peak), with the lag in ms and degrees."""
    f = stats.get("frequency_hz")
    ph = stats.get("phase_deg")
    if not f or ph is None or len(t) < 2:
        return
    lag_s = -ph / 360.0 / f
    last = t[-1] - 1.0 / f - max(lag_s, 0.0)  # a peak whose lagged copy is still on the plot
    window = (t >= last - 1.0 / f) & (t <= last)
    if not window.any() or not np.isfinite(r_deg[window]).any():
        return
    k = np.nanargmax(np.where(window, r_deg, -np.inf))
    t0, y0 = t[k], r_deg[k]
    ax.annotate("", xy=(t0 + lag_s, y0), xytext=(t0, y0),
                arrowprops=dict(arrowstyle="<->", color="darkorange", lw=1.4))
    ax.axvline(t0, color="darkorange", lw=0.8, ls=":")
    ax.axvline(t0 + lag_s, color="darkorange", lw=0.8, ls=":")
    ax.text(t0 + lag_s / 2, y0, f" phase lag {lag_s * 1e3:.0f} ms ({-ph:.1f}°)",
            color="darkorange", fontsize=8, ha="center", va="bottom")


def plot_latency_histograms(run, summary):
    """latency_hist.png: plant -> agent, agent compute, agent -> plant and the loop (state
    published -> command received by the plant), every joint and phase pooled. False when the
    phase traces have no latency columns."""
    hops = {"plant -> agent": [], "agent compute": [], "agent -> plant": [], "loop": []}
    n = len(summary.get("joints", []))
    for path in sorted(glob.glob(os.path.join(run, "phases", "*.trace.csv"))):
        with open(path, newline="") as f:
            reader = csv.reader(f)
            index = {name: i for i, name in enumerate(next(reader))}
            rows = [r for r in reader if r]
        for j in range(1, n + 1):
            names = [f"{g}{j}" for g in ("state_pub_ns", "agent_rx_ns", "agent_tx_ns", "plant_rx_ns")]
            if any(x not in index for x in names):
                return False
            sp, ar, at, pr = (np.array([float(r[index[x]]) for r in rows]) for x in names)
            ok = (sp > 0) & (ar > 0) & (at > 0) & (pr > 0)
            hops["plant -> agent"].append((ar - sp)[ok] * 1e-3)
            hops["agent compute"].append((at - ar)[ok] * 1e-3)
            hops["agent -> plant"].append((pr - at)[ok] * 1e-3)
            hops["loop"].append((pr - sp)[ok] * 1e-3)
    if not hops["loop"] or not np.concatenate(hops["loop"]).size:
        return False
    fig, axes = plt.subplots(2, 2, figsize=(9, 6))
    for ax, (name, parts) in zip(axes.flat, hops.items()):
        v = np.concatenate(parts)
        if v.size:
            hi = np.percentile(v, 99.9)
            ax.hist(np.clip(v, None, hi), bins=100, color="tab:blue", alpha=0.8, label=f"{v.size} samples")
            ax.axvline(np.percentile(v, 50), color="k", lw=1, label=f"p50 {np.percentile(v, 50):.1f} µs")
            ax.axvline(np.percentile(v, 99), color="tab:red", lw=1, ls="--",
                       label=f"p99 {np.percentile(v, 99):.1f} µs")
        ax.set_yscale("log")
        ax.set_title(name, fontsize=10)
        ax.set_xlabel("latency (µs; clipped at p99.9)")
        ax.set_ylabel("joint-ticks")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"jointnet {summary['experiment']} (realtime): latency per hop, all joints", fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(run, "latency_hist.png"), dpi=85)
    plt.close(fig)
    return True


if __name__ == "__main__":
    sys.exit(main())
