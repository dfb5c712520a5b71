#!/usr/bin/env python3
"""The table and the plot of bench/scaling_bench.sh (issue 14, target 6).

    bench/scaling_summary.py OUT_DIR CORES N...

Reads OUT_DIR's ping-pong, design, lockstep and realtime outputs, prints one Markdown row per n
and writes OUT_DIR/scaling.json and OUT_DIR/scaling.png (if matplotlib is installed)."""
import json
import os
import sys


def last_json(path):
    """The last JSON line of a file (the plant's summary), or None."""
    try:
        lines = [l for l in open(path).read().splitlines() if l.strip().startswith("{")]
        return json.loads(lines[-1]) if lines else None
    except OSError:
        return None


def cpu(path):
    user, sys_ = open(path).read().split()[-2:]
    return float(user) + float(sys_)


def roles(path):
    """run_local.sh's CPU_OUT: CPU seconds per role (plant, agent1..n, designer), or None."""
    try:
        r = {}
        for line in open(path):
            role, user, sys_ = line.split()
            r[role] = float(user) + float(sys_)
        return r
    except (OSError, ValueError):
        return None


def main():
    out, cores, ns = sys.argv[1], int(sys.argv[2]), [int(n) for n in sys.argv[3:]]
    pp = json.load(open(f"{out}/pingpong5000.json"))
    rtt = pp["rtt_us"]["p50"]
    cpu_rtt = (cpu(f"{out}/pingpong5000.cpu") - cpu(f"{out}/pingpong1000.cpu")) / 4000 * 1e6
    rows = []
    for n in ns:
        r = {"n": n}
        t0, t1 = (float(x) for x in open(f"{out}/design{n}.time").read().split())
        r["design_s"] = t1 - t0
        short, long_ = last_json(f"{out}/lock{n}.short.json"), last_json(f"{out}/lock{n}.long.json")
        if short and long_ and long_.get("exit_code", 0) == 0 and "tick_wall_us" in long_:
            r["tick_us"] = long_["tick_wall_us"]["p50"]
            r["cpu_per_tick_us"] = ((cpu(f"{out}/lock{n}.long.cpu") - cpu(f"{out}/lock{n}.short.cpu"))
                                    / (long_["ticks"] - short["ticks"]) * 1e6)
            rs, rl = roles(f"{out}/lock{n}.short.roles"), roles(f"{out}/lock{n}.long.roles")
            if rs and rl:
                per = {k: (rl[k] - rs[k]) / (long_["ticks"] - short["ticks"]) * 1e6 for k in rl}
                r["plant_cpu_per_tick_us"] = per["plant"]
                r["agent_cpu_per_tick_us"] = sum(v for k, v in per.items()
                                                 if k.startswith("agent")) / n
            r["physics_us"] = long_["physics_per_tick_us"]["p50"]
            r["publish_us"] = long_["measure_publish_per_tick_us"]["p50"]
        rt = last_json(f"{out}/rt{n}.json")
        if rt and rt.get("ticks"):
            r["missed_pct"] = rt["missed_commands"] / (rt["ticks"] * rt["joints"]) * 100
            lat = rt.get("latency_us") or {}
            r["loop_p99_us"] = lat.get("p99")
            r["rt_exit"] = rt.get("exit_code", 0)
        r["goal_us"] = n / cores * rtt
        rows.append(r)

    def f(v, fmt="{:.1f}"):
        return "—" if v is None else fmt.format(v)

    print(f"Ping-pong floor: RTT p50 {rtt:.1f} µs, CPU per round trip {cpu_rtt:.1f} µs "
          f"(both processes), {cores} cores.")
    print()
    print("| n | design ms | lockstep tick p50 µs | goal n/cores × RTT µs | tick / goal | tick / n µs "
          "| CPU per tick µs | CPU per tick / n µs | CPU floor (CPU / cores) µs | plant CPU per tick "
          "µs | plant CPU per tick / n µs | agent CPU per tick µs (mean) | plant CVODE µs "
          "/ sample | plant publish µs / tick | realtime missed % | realtime loop p99 µs |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        tick, c = r.get("tick_us"), r.get("cpu_per_tick_us")
        print(f"| {r['n']} | {r['design_s'] * 1e3:.0f} | {f(tick)} | {r['goal_us']:.1f} "
              f"| {f(tick / r['goal_us'] if tick else None, '{:.2f}')} "
              f"| {f(tick / r['n'] if tick else None)} | {f(c)} | {f(c / r['n'] if c else None)} "
              f"| {f(c / cores if c else None)} | {f(r.get('plant_cpu_per_tick_us'))} "
              f"| {f(r['plant_cpu_per_tick_us'] / r['n'] if 'plant_cpu_per_tick_us' in r else None)} "
              f"| {f(r.get('agent_cpu_per_tick_us'))} | {f(r.get('physics_us'))} | {f(r.get('publish_us'))} "
              f"| {f(r.get('missed_pct'), '{:.3f}')} | {f(r.get('loop_p99_us'), '{:.0f}')} |")
    json.dump({"rtt_us": rtt, "cpu_per_rtt_us": cpu_rtt, "cores": cores, "rows": rows},
              open(f"{out}/scaling.json", "w"), indent=2)
    md = os.environ.get("SUMMARY_MD")
    ok_rows = [r for r in rows if "tick_us" in r]
    if md and ok_rows:
        worst = max(ok_rows, key=lambda r: r["tick_us"] / r["goal_us"] if r["n"] > 1 else 0)
        met = all(r["tick_us"] <= r["goal_us"] for r in ok_rows if r["n"] > 1)
        with open(md, "a") as f:
            f.write(f"| 6. Lockstep tick grows no faster than n / cores x RTT (n = "
                    f"{', '.join(str(r['n']) for r in ok_rows)}) | worst n = {worst['n']}: "
                    f"{worst['tick_us']:.0f} us = {worst['tick_us'] / worst['goal_us']:.2f}x the line "
                    f"| RTT {rtt:.1f} us, same run | {'met' if met else '**not met**'} |\n")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("(no plot: python3-matplotlib is not installed)")
        return
    ok = [r for r in rows if "tick_us" in r]
    x = [r["n"] for r in ok]
    fig, ax = plt.subplots(1, 3, figsize=(16, 4.8))
    ax[0].plot(x, [r["tick_us"] for r in ok], "o-", label="lockstep tick p50")
    ax[0].plot(x, [r["goal_us"] for r in ok], "k--", label=f"goal: n / {cores} cores × RTT ({rtt:.0f} µs)")
    ax[0].plot(x, [r["cpu_per_tick_us"] / cores for r in ok], "s:", label="CPU floor: CPU per tick / cores")
    ax[0].set_xlabel("agents n")
    ax[0].set_ylabel("µs")
    ax[0].set_xscale("log", base=2)
    ax[0].set_yscale("log")
    ax[0].set_title("Lockstep tick against n")
    ax[0].legend(fontsize=8)
    ax[1].plot(x, [r["tick_us"] / r["n"] for r in ok], "o-", label="tick / n")
    ax[1].plot(x, [r["cpu_per_tick_us"] / r["n"] for r in ok], "s-", label="CPU per tick / n")
    split = [r for r in ok if "plant_cpu_per_tick_us" in r]
    ax[1].plot([r["n"] for r in split], [r["plant_cpu_per_tick_us"] / r["n"] for r in split], "v-",
               label="plant CPU per tick / n")
    ax[1].plot([r["n"] for r in split], [r["agent_cpu_per_tick_us"] for r in split], "d-",
               label="agent CPU per tick (mean)")
    ax[1].plot(x, [r["physics_us"] for r in ok], "^-", label="plant CVODE per sample")
    ax[1].set_xlabel("agents n")
    ax[1].set_ylabel("µs")
    ax[1].set_xscale("log", base=2)
    ax[1].set_title("Per-agent cost, and the plant's physics")
    ax[1].legend(fontsize=8)
    rt_rows = [r for r in rows if r.get("missed_pct") is not None]
    ax[2].plot([r["n"] for r in rt_rows], [r["missed_pct"] for r in rt_rows], "o-", color="C3")
    ax[2].axhline(0.1, color="k", ls="--", label="0.1 % (target 3)")
    ax[2].set_xlabel("agents n")
    ax[2].set_ylabel("missed commands, % of ticks × joints")
    ax[2].set_xscale("log", base=2)
    ax[2].set_yscale("symlog", linthresh=0.01)
    ax[2].set_ylim(bottom=0)
    ax[2].set_title("Realtime 1 kHz: missed commands")
    ax[2].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(f"{out}/scaling.png", dpi=110)
    print(f"plot: {out}/scaling.png")


if __name__ == "__main__":
    main()
