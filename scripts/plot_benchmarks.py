#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Scaling plot and median table from `coconav_bench --benchmark_format=json` output.

Reads one JSON file written with --benchmark_repetitions=N (aggregates `median` are used when
present, else the mean of the repetitions), and writes
  - a PNG: BM_Cycle median time per cycle against pedestrians, one line per horizon, with the
    MPPI baseline (BM_MppiCycle, each sample count) at H = 12 on the same axes (log-log), and
    the targets of docs/performance.md as dotted markers;
  - on stdout: a Markdown table of the medians (real and CPU time, microseconds) of every
    benchmark, and the BM_Cycle / BM_MppiCycle ratios at equal pedestrians.

Usage: scripts/plot_benchmarks.py bench.json docs/figures/performance_scaling.png [--time cpu]
"""

import argparse
import collections
import json
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

UNIT_TO_US = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}


def load_medians(path):
    """name -> {'real_us', 'cpu_us', counters...} (median aggregate, else mean of runs)."""
    with open(path) as f:
        data = json.load(f)
    runs = collections.defaultdict(list)
    medians = {}
    for b in data["benchmarks"]:
        scale = UNIT_TO_US[b.get("time_unit", "ns")]
        row = {"real_us": b["real_time"] * scale, "cpu_us": b["cpu_time"] * scale}
        for k, v in b.items():
            if k not in row and isinstance(v, (int, float)) and k not in (
                    "real_time", "cpu_time", "iterations", "repetitions", "repetition_index",
                    "threads", "family_index", "per_family_instance_index"):
                row[k] = v
        name = b.get("run_name", b["name"])
        if b.get("run_type") == "aggregate":
            if b.get("aggregate_name") == "median":
                medians[name] = row
        else:
            runs[name].append(row)
    for name, rows in runs.items():
        if name not in medians:
            medians[name] = {k: sum(r[k] for r in rows) / len(rows) for k in rows[0]}
    return medians, data.get("context", {})


def args_of(name):
    return {k: int(v) for k, v in re.findall(r"(\w+):(\d+)", name)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("json")
    ap.add_argument("png")
    ap.add_argument("--time", choices=("real", "cpu"), default="real",
                    help="which time to plot (default: real)")
    a = ap.parse_args()
    med, ctx = load_medians(a.json)
    key = a.time + "_us"

    cycle = collections.defaultdict(dict)  # horizon -> peds -> us
    mppi = collections.defaultdict(dict)   # samples -> peds -> us
    for name, row in med.items():
        p = args_of(name)
        if name.startswith("BM_Cycle/"):
            cycle[p["horizon"]][p["peds"]] = row[key]
        elif name.startswith("BM_MppiCycle/"):
            mppi[p["samples"]][p["peds"]] = row[key]

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for h in sorted(cycle):
        xs = sorted(cycle[h])
        ax.plot(xs, [cycle[h][x] for x in xs], "o-", label=f"CoCoNav cycle, H = {h}")
    for s in sorted(mppi):
        xs = sorted(mppi[s])
        ax.plot(xs, [mppi[s][x] for x in xs], "s--", label=f"MPPI, {s} samples x 56 steps")
    ax.plot([12], [250], "kv", label="target: 250 us at 12 peds (H = 12)")
    ax.plot([48], [1000], "k^", label="target: 1 ms at 48 peds (H = 12)")
    if 12 in cycle and cycle[12]:
        xs = sorted(cycle[12])
        x0 = xs[0]
        ax.plot(xs, [cycle[12][x0] * x / x0 for x in xs], "k:", lw=0.8,
                label="linear growth from the smallest crowd (H = 12)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("pedestrians in the scene")
    ax.set_ylabel(f"median {a.time} time per cycle [us]")
    ax.set_title("Per-cycle cost, one core, Release")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(a.png, dpi=130)

    out = sys.stdout
    out.write(f"Host: {ctx.get('host_name', '?')}, {ctx.get('num_cpus', '?')} CPUs at "
              f"{ctx.get('mhz_per_cpu', '?')} MHz, load {ctx.get('load_avg', '?')}\n\n")
    out.write("| benchmark | median real [us] | median CPU [us] | counters |\n|---|---|---|---|\n")
    for name in sorted(med, key=lambda n: (n.split("/")[0], list(args_of(n).values()))):
        row = med[name]
        counters = ", ".join(f"{k}={v:.3g}" for k, v in sorted(row.items())
                             if k not in ("real_us", "cpu_us"))
        out.write(f"| {name} | {row['real_us']:.2f} | {row['cpu_us']:.2f} | {counters} |\n")
    out.write("\n| pedestrians | BM_Cycle H=12 / BM_MppiCycle (real) | (CPU) |\n|---|---|---|\n")
    for s in sorted(mppi):
        for peds in sorted(mppi[s]):
            c = med.get(f"BM_Cycle/peds:{peds}/horizon:12")
            m = med.get(f"BM_MppiCycle/samples:{s}/peds:{peds}")
            if c and m:
                out.write(f"| {peds} ({s} samples) | {c['real_us'] / m['real_us']:.4f} | "
                          f"{c['cpu_us'] / m['cpu_us']:.4f} |\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
