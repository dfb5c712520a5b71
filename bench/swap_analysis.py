#!/usr/bin/env python3
"""Analysis of bench/swap_bench.sh: swap_analysis.py OUT_DIR SWAPS [--markdown=FILE]
-> one JSON line + SUMMARY lines (+ the swap rows of the `make bench` summary appended to FILE).

Reads OUT_DIR/{cli,cli_fixed,set,client,client_fixed}.txt (the `swap_result` lines of
`jointnet swap`), OUT_DIR/trace.csv (the plant's per-tick trace: tick, tick_wake_ns) and
OUT_DIR/plant.json (the plant's summary). Every time is CLOCK_MONOTONIC ns of this host.
"""
import bisect
import csv
import json
import os
import statistics
import sys

WAYS = ("cli", "cli_fixed", "cli_default_profile", "set", "client", "client_fixed")
PARTS = ("total_ms", "design_ms", "participant_ms", "pdp_ms", "edp_ms", "local_ms", "stage_ms",
         "lead_ms", "lead_ticks")


def stats(v):
    v = sorted(v)
    if not v:
        return None
    p90 = v[min(len(v) - 1, int(round(0.9 * (len(v) - 1))))]
    return {"median": round(statistics.median(v), 2), "p90": round(p90, 2),
            "max": round(v[-1], 2), "min": round(v[0], 2), "n": len(v)}


def read_trace(path):
    ticks, wakes = [], []
    with open(path) as f:
        r = csv.reader(f)
        h = next(r)
        ct, cw = h.index("tick"), h.index("tick_wake_ns")
        for row in r:
            if int(row[cw]) > 0:
                ticks.append(int(row[ct]))
                wakes.append(int(row[cw]))
    return ticks, wakes


def analyse(path, ticks, wakes):
    wake = dict(zip(ticks, wakes))
    res = []
    if os.path.exists(path):
        for line in open(path):
            if line.startswith("swap_result"):
                res.append(dict(t.split("=", 1) for t in line.split()[1:]))
    parts = {k: [] for k in PARTS}
    outcomes = {}
    for x in res:
        outcomes[x["outcome"]] = outcomes.get(x["outcome"], 0) + 1
        if x["outcome"] != "committed":
            continue
        k = int(x["activation_tick"])
        if wake.get(k, 0) == 0:
            continue
        ms = lambda a, b: (int(x[a]) - int(x[b])) / 1e6
        start, send, commit = int(x["start_ns"]), int(x["send_ns"]), int(x["commit_ns"])
        parts["total_ms"].append((wake[k] - start) / 1e6)
        parts["local_ms"].append((send - start) / 1e6)
        parts["stage_ms"].append((commit - send) / 1e6)
        parts["lead_ms"].append((wake[k] - commit) / 1e6)
        at = bisect.bisect_right(wakes, commit) - 1  # the plant's tick when the commit was written
        if at >= 0:
            parts["lead_ticks"].append(k - ticks[at])
        if "loaded_ns" in x:  # a one-shot swap (or a client's first)
            parts["design_ms"].append(ms("loaded_ns", "start_ns"))
            parts["participant_ms"].append(ms("participant_ns", "checked_ns"))
            if int(x.get("designer_pdp_ns", 0)) > 0:
                pdp = int(x["designer_pdp_ns"])
                edp = max(int(x["request_matched_ns"]), int(x["reply_matched_ns"]))
                parts["pdp_ms"].append((pdp - int(x["participant_ns"])) / 1e6)
                parts["edp_ms"].append((edp - pdp) / 1e6)
    return {"swaps": len(res), "outcomes": outcomes,
            "committed": outcomes.get("committed", 0), "measured": len(parts["total_ms"]),
            **{k: stats(v) for k, v in parts.items()}}


def markdown_rows(out):
    """The rows of the `make bench` summary table (bench/run_all.sh) for the swap targets."""
    def med(way):
        a = out.get(way) or {}
        t = a.get("total_ms") if isinstance(a, dict) else None
        return t["median"] if t else None

    def row(target, way, base, goal):
        fig, ref = med(way), med(base)
        ratio = f" ({fig / ref:.2f}x)" if fig is not None and ref else ""
        verdict = "not measured" if fig is None else ("met" if fig < goal else "not met")
        fig_s = "-" if fig is None else f"{fig:.1f} ms median"
        ref_s = "-" if ref is None else f"{ref:.1f} ms ({base}){ratio}"
        return f"| {target} | {fig_s} | {ref_s} | {verdict} |\n"

    load = f"load {out.get('load_start')} -> {out.get('load_end')}"
    return (row(f"swap, one-shot `jointnet swap` < 100 ms ({load})", "cli", "cli_fixed", 100.0) +
            row("swap, long-lived client (protocol) < 10 ms", "client_after_first",
                "client_fixed_after_first", 10.0) +
            row("swap, `jointnet swap --set Q5=2` < 100 ms", "set", "cli_fixed", 100.0))


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--markdown=")]
    md = [a.split("=", 1)[1] for a in sys.argv[1:] if a.startswith("--markdown=")]
    d, want = args[0], int(args[1])
    ticks, wakes = read_trace(f"{d}/trace.csv")
    out = {w: analyse(f"{d}/{w}.txt", ticks, wakes) for w in WAYS}
    for w in ("client", "client_fixed"):  # the first includes participant creation + discovery
        res = [l for l in open(f"{d}/{w}.txt") if l.startswith("swap_result")] \
            if os.path.exists(f"{d}/{w}.txt") else []
        if len(res) > 1:
            with open(f"{d}/{w}_rest.txt", "w") as f:
                f.writelines(res[1:])
            out[w + "_after_first"] = analyse(f"{d}/{w}_rest.txt", ticks, wakes)
    try:
        plant = json.loads(open(f"{d}/plant.json").read().strip().splitlines()[-1])
    except (OSError, ValueError, IndexError):
        plant = {}
    out["plant_missed_commands"] = plant.get("missed_commands")
    out["plant_ticks"] = plant.get("ticks")
    for name in ("load_start", "load_end"):
        try:
            out[name] = open(f"{d}/{name}").read().strip()
        except OSError:
            out[name] = None
    out["swaps_per_way"] = want
    print(json.dumps(out))
    for path in md:  # appended to the `make bench` summary
        with open(path, "a") as f:
            f.write(markdown_rows(out))
    med = lambda a, key: a[key]["median"] if a.get(key) else None
    for name, a in out.items():
        if not isinstance(a, dict) or "total_ms" not in a:
            continue
        t = a["total_ms"] or {}
        print(f"SUMMARY {name}: swaps={a['swaps']} outcomes={a['outcomes']} total median="
              f"{t.get('median')} ms p90={t.get('p90')} max={t.get('max')} (medians: design "
              f"{med(a, 'design_ms')}, participant {med(a, 'participant_ms')}, pdp "
              f"{med(a, 'pdp_ms')}, edp {med(a, 'edp_ms')}, local {med(a, 'local_ms')}, stage "
              f"{med(a, 'stage_ms')}, lead {med(a, 'lead_ms')} ms = {med(a, 'lead_ticks')} ticks)")


if __name__ == "__main__":
    main()
