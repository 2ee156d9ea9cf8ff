#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""How large the issued radii are against the scores they had to cover.

Reads the per-step traces of `coconav_crowdnav --figures DIR` (<stem>_steps.csv: the joint score
s<tau> that matured at a step and the threshold iq<tau> that had been issued for it, both in the
planner's units, i.e. normalised by the per-pedestrian scales) and prints, per directory,
method and flow, for tau = 1, 3, 6 and 12:
  s90 / s99   90 % and 99 % quantile of the matured joint scores, pooled over the episodes
  q median    median of the thresholds issued for those scores
  ratio       q median / s90: 1 is a calibrator whose typical radius is the score quantile its
              target coverage asks for; larger is radius spent on adapting
  miss        share of the scores above their threshold (the target is the calibrator's delta)
Standard library only, so it runs with any Python 3.

Usage: scripts/radius_efficiency.py DIR [DIR ...]
"""

import statistics

from figure_traces import episodes, run

TAUS = (1, 3, 6, 12)


def quantile(sorted_values, p):
    return sorted_values[int(p * (len(sorted_values) - 1))]


def main(dirs):
    groups = {}
    for d, ep, steps in episodes(dirs):
        key = (d, ep["method"], ep["scenario"], ep["peds"])
        acc = groups.setdefault(key, {t: ([], []) for t in TAUS})
        for row in steps:
            for t in TAUS:
                s, q = row.get(f"s{t}", ""), row.get(f"iq{t}", "")
                if s != "" and q != "":
                    acc[t][0].append(float(s))
                    acc[t][1].append(float(q))
    if not groups:
        return 2
    print("| traces | method | flow | peds | tau | scores | s90 | s99 | q median | ratio | miss |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for (d, method, scenario, peds), acc in sorted(groups.items()):
        for t in TAUS:
            scores, issued = acc[t]
            if not scores:
                continue
            miss = sum(1 for s, q in zip(scores, issued) if s > q) / len(scores)
            srt = sorted(scores)
            s90, s99 = quantile(srt, 0.9), quantile(srt, 0.99)
            qmed = statistics.median(issued)
            ratio = f"{qmed / s90:.1f}" if s90 > 0 else "-"
            print(f"| {d} | {method} | {scenario} | {peds} | {t} | {len(scores)} | {s90:.2f} "
                  f"| {s99:.2f} | {qmed:.2f} | {ratio} | {100 * miss:.1f}% |")
    return 0


if __name__ == "__main__":
    run(main, __doc__)
