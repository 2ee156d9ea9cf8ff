#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Figures from the per-episode traces written by `coconav_crowdnav --figures DIR`.

For every episode <stem> in DIR (files <stem>_steps.csv, _peds.csv, _meta.json and optionally
_pred.csv) this writes, into DIR (or --out):
  <stem>_snapshots.png    four snapshots (t1..t4 at 20/40/60/80 % of the episode): robot path so
                          far, pedestrians (body discs), calibrated discs of radius
                          q_eff^1 + pedestrian radius around the tau = 1 forecasts (around the
                          observed positions when no forecasts were recorded), static obstacles
  <stem>_velocity.png     linear and angular velocity (executed and commanded) over time
  <stem>_calibration.png  calibration error s_k^tau - q_issued^tau over time for tau = 1, H/2, H
                          (only when the planner reported calibration diagnostics)

Usage: scripts/plot_figures.py DIR [--out OUTDIR] [--only SUBSTRING]
"""

import argparse
import csv
import glob
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def fnum(s):
    return float(s) if s not in ("", None) else math.nan


def load_episode(stem):
    steps = read_csv(stem + "_steps.csv")
    peds = {}
    for r in read_csv(stem + "_peds.csv"):
        peds.setdefault(int(r["step"]), []).append(
            (int(r["id"]), fnum(r["x"]), fnum(r["y"]), fnum(r["radius"])))
    pred = {}
    if os.path.exists(stem + "_pred.csv"):
        for r in read_csv(stem + "_pred.csv"):
            if int(r["tau"]) == 1:
                pred.setdefault(int(r["step"]), {})[int(r["id"])] = (fnum(r["x"]), fnum(r["y"]))
    with open(stem + "_meta.json") as f:
        meta = json.load(f)
    return steps, peds, pred, meta


def horizon_of(steps):
    if not steps:
        return 0
    return sum(1 for k in steps[0].keys() if k.startswith("q") and k[1:].isdigit())


def plot_snapshots(stem, out, steps, peds, pred, meta):
    n = len(steps)
    if n == 0:
        return
    ep = meta["episode"]
    rr = meta["robot_radius_m"]
    xs = [fnum(s["x"]) for s in steps]
    ys = [fnum(s["y"]) for s in steps]
    fig, axes = plt.subplots(1, 4, figsize=(16, 4.6))
    for ax, frac in zip(axes, (0.2, 0.4, 0.6, 0.8)):
        k = min(n - 1, int(frac * n))
        s = steps[k]
        ax.plot(xs[: k + 1], ys[: k + 1], color="tab:green", lw=2, label="robot path")
        ax.add_patch(Circle((xs[k], ys[k]), rr, color="tab:green", alpha=0.8))
        q1 = fnum(s.get("q1", ""))
        for pid, px, py, pr in peds.get(int(s["step"]), []):
            ax.add_patch(Circle((px, py), pr, color="tab:blue", alpha=0.8))
            if math.isfinite(q1):
                cx, cy = pred.get(int(s["step"]), {}).get(pid, (px, py))
                ax.add_patch(Circle((cx, cy), q1 + pr, color="tab:red", alpha=0.25, lw=0))
        for cx, cy, r in meta["discs"]:
            ax.add_patch(Circle((cx, cy), r, color="0.4"))
        for ax_, ay, bx, by in meta["segments"]:
            ax.plot([ax_, bx], [ay, by], color="0.4", lw=2)
        ax.plot(*ep["start"], "ks", ms=6)
        ax.plot(*ep["goal"], "k*", ms=10)
        ax.set_title("t = %.1f s" % fnum(s["t"]))
        ax.set_aspect("equal")
        lo_x = min(min(xs), ep["goal"][0], ep["start"][0], 0.0) - 1.0
        hi_x = max(max(xs), ep["goal"][0], ep["start"][0], 10.0) + 1.0
        lo_y = min(min(ys), ep["goal"][1], ep["start"][1]) - 1.0
        hi_y = max(max(ys), ep["goal"][1], ep["start"][1]) + 1.0
        ax.set_xlim(lo_x, hi_x)
        ax.set_ylim(lo_y, hi_y)
        ax.set_xlabel("x (m)")
    axes[0].set_ylabel("y (m)")
    fig.suptitle("%s  %s  peds=%d  seed=%d  %s" % (
        ep["scenario"], ep["method"], ep["peds"], ep["seed"],
        "success" if ep["success"] else ("timeout" if ep["timeout"] else "failure")))
    fig.tight_layout()
    fig.savefig(os.path.join(out, os.path.basename(stem) + "_snapshots.png"), dpi=110)
    plt.close(fig)


def plot_velocity(stem, out, steps):
    t = [fnum(s["t"]) for s in steps]
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 3.6))
    a.plot(t, [fnum(s["v"]) for s in steps], label="v")
    a.plot(t, [fnum(s["v_cmd"]) for s in steps], "--", label="v_cmd", alpha=0.7)
    a.set_xlabel("t (s)")
    a.set_ylabel("linear velocity (m/s)")
    a.legend()
    b.plot(t, [fnum(s["omega"]) for s in steps], label="omega")
    b.plot(t, [fnum(s["omega_cmd"]) for s in steps], "--", label="omega_cmd", alpha=0.7)
    b.set_xlabel("t (s)")
    b.set_ylabel("angular velocity (rad/s)")
    b.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(out, os.path.basename(stem) + "_velocity.png"), dpi=110)
    plt.close(fig)


def plot_calibration(stem, out, steps):
    H = horizon_of(steps)
    if H == 0:
        return False
    taus = sorted({1, max(1, H // 2), H})
    fig, axes = plt.subplots(len(taus), 1, figsize=(9, 2.4 * len(taus)), sharex=True)
    if len(taus) == 1:
        axes = [axes]
    any_data = False
    for ax, tau in zip(axes, taus):
        t, err = [], []
        for s in steps:
            sc, iq = fnum(s.get("s%d" % tau, "")), fnum(s.get("iq%d" % tau, ""))
            if math.isfinite(sc) and math.isfinite(iq):
                t.append(fnum(s["t"]))
                err.append(sc - iq)
        any_data = any_data or bool(t)
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.plot(t, err, lw=1)
        ax.set_ylabel("h=%d: s - q (m)" % tau)
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    if any_data:
        fig.savefig(os.path.join(out, os.path.basename(stem) + "_calibration.png"), dpi=110)
    plt.close(fig)
    return any_data


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("dir")
    ap.add_argument("--out", default=None)
    ap.add_argument("--only", default="", help="only episodes whose stem contains this")
    args = ap.parse_args()
    out = args.out or args.dir
    os.makedirs(out, exist_ok=True)
    stems = sorted(p[: -len("_steps.csv")] for p in glob.glob(os.path.join(args.dir, "*_steps.csv")))
    stems = [s for s in stems if args.only in os.path.basename(s)]
    if not stems:
        print("no traces in %s" % args.dir, file=sys.stderr)
        return 1
    for stem in stems:
        steps, peds, pred, meta = load_episode(stem)
        plot_snapshots(stem, out, steps, peds, pred, meta)
        plot_velocity(stem, out, steps)
        plot_calibration(stem, out, steps)
        print(os.path.basename(stem))
    return 0


if __name__ == "__main__":
    sys.exit(main())
