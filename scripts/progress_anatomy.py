#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Where an episode's time goes: progress along the start-goal line over time.

Reads the per-episode traces of `coconav_crowdnav --figures DIR` (files <stem>_steps.csv and
<stem>_meta.json) and prints, per directory, method and flow, over the episodes found:
  t25 / t50 / t75   median time (s) at which the robot first covered 25 / 50 / 75 % of the
                    straight-line start-goal distance (progress = 1 - |goal - p| / |goal - start|);
                    an episode that never got there counts as the time limit (reported as ">T"
                    when more than half never did)
  t25->end          median time from t25 to the end of the successful episodes
  away              share of the path length driven while the distance to the goal grew
  SR                share of the episodes that arrived
  outside           episodes whose robot centre left the crowd area's x-range [0, 10] m by
                    more than 0.5 m (it walked around the crowd instead of through it; in the
                    scene with side walls, `--side-walls`, it cannot), and how many of the
                    arrivals did
Standard library only, so it runs with any Python 3.

Usage: scripts/progress_anatomy.py DIR [DIR ...]
"""

import math
import statistics

AREA_M = 10.0  # the crowd area [0, 10] x [0, 10] m of docs/evaluation.md
OUTSIDE_M = 0.5  # beyond its side edges by more than this counts as outside

from figure_traces import episodes, run


def anatomy(ep, steps):
    gx, gy = ep["goal"]
    sx, sy = ep["start"]
    length = math.hypot(gx - sx, gy - sy)
    first = {0.25: None, 0.5: None, 0.75: None}
    away = 0.0
    total = 0.0
    prev = None
    outside = False
    for r in steps:
        x, y, t = float(r["x"]), float(r["y"]), float(r["t"])
        outside = outside or x < -OUTSIDE_M or x > AREA_M + OUTSIDE_M
        dist = math.hypot(gx - x, gy - y)
        prog = 1.0 - dist / length
        for f in first:
            if first[f] is None and prog >= f:
                first[f] = t
        if prev is not None:
            seg = math.hypot(x - prev[0], y - prev[1])
            total += seg
            if dist > prev[2]:
                away += seg
        prev = (x, y, dist)
    return first, away, total, outside


def median_or_limit(values, limit):
    reached = [v for v in values if v is not None]
    if len(reached) * 2 <= len(values):
        return f">{limit:.0f}"
    padded = [v if v is not None else limit for v in values]
    return f"{statistics.median(padded):.0f}"


def main(dirs):
    groups = {}
    for d, ep, steps in episodes(dirs):
        if steps:
            groups.setdefault((d, ep["method"], ep["scenario"], ep["peds"]), []).append((ep, steps))
    if not groups:
        return 2
    print("| traces | method | flow | peds | episodes | SR | t25 (s) | t50 (s) | t75 (s) "
          "| t25->end, arrivals (s) | away | outside (arrivals) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for (d, method, scenario, peds), eps in sorted(groups.items()):
        t = {0.25: [], 0.5: [], 0.75: []}
        tail = []
        away = total = 0.0
        arrived = 0
        outside = outside_arrived = 0
        limit = 0.0
        for ep, steps in eps:
            first, a, tot, out = anatomy(ep, steps)
            outside += out
            outside_arrived += out and ep["success"]
            limit = max(limit, float(ep["time_s"]))
            for f in t:
                t[f].append(first[f])
            away += a
            total += tot
            if ep["success"]:
                arrived += 1
                if first[0.25] is not None:
                    tail.append(float(ep["time_s"]) - first[0.25])
        tail_s = f"{statistics.median(tail):.0f}" if tail else "-"
        away_s = f"{100 * away / total:.0f}%" if total > 0 else "-"
        print(f"| {d} | {method} | {scenario} | {peds} | {len(eps)} | {100 * arrived / len(eps):.0f}% "
              f"| {median_or_limit(t[0.25], limit)} | {median_or_limit(t[0.5], limit)} "
              f"| {median_or_limit(t[0.75], limit)} | {tail_s} | {away_s} "
              f"| {outside} ({outside_arrived}) |")
    return 0


if __name__ == "__main__":
    run(main, __doc__)
