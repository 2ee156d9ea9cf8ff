#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Markdown table in the layout of the paper's Table I from a `coconav_crowdnav --json` file.

Rows: scenario x method; column groups: pedestrian counts; cells SR, MD(m), CR, NT(s), PL(m).
SR and CR in percent; MD/NT/PL as mean ± std (NT and PL over successful episodes; '-' when no
episode succeeded). With --extras, a second table lists the library's own observables
(nominal/contingency/braking fractions, N and B rates, violation rate vs bound, cycle time).

Usage: scripts/make_table.py results.json [--shift] [--extras] > table.md
"""

import argparse
import json
import sys

NAMES = {"opposing": "Opposing Flow", "intersecting": "Intersecting Flow",
         "unstructured": "Unstructured Flow"}


def pm(mean, std):
    if mean is None:
        return "-"
    return "%.2f±%.2f" % (mean, std if std is not None else 0.0)


def pct(x):
    return "-" if x is None else "%.0f%%" % (100.0 * x)


def num(x, f="%.3f"):
    return "-" if x is None else f % x


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("json")
    ap.add_argument("--shift", action="store_true", help="use the runs with the shift enabled")
    ap.add_argument("--extras", action="store_true")
    args = ap.parse_args()
    with open(args.json) as f:
        doc = json.load(f)
    runs = [r for r in doc["runs"] if bool(r.get("shift", False)) == args.shift]
    scenarios, methods, peds = [], {}, []
    for r in runs:
        if r["scenario"] not in scenarios:
            scenarios.append(r["scenario"])
        methods.setdefault(r["scenario"], [])
        if r["method"] not in methods[r["scenario"]]:
            methods[r["scenario"]].append(r["method"])
        if r["peds"] not in peds:
            peds.append(r["peds"])
    peds.sort()
    by = {(r["scenario"], r["method"], r["peds"]): r for r in runs}
    head = "| Env | Method |" + "".join(
        " SR | MD(m) | CR | NT(s) | PL(m) |" for _ in peds)
    group = "| | |" + "".join(" **Ped=%d** | | | | |" % p for p in peds)
    print(group)
    print("|---|---|" + "---|---|---|---|---|" * len(peds))
    print(head)
    for sc in scenarios:
        for m in methods[sc]:
            cells = []
            for p in peds:
                r = by.get((sc, m, p))
                if r is None:
                    cells += ["-"] * 5
                    continue
                cells += [pct(r["SR"]), pm(r["MD_mean"], r["MD_std"]), pct(r["CR"]),
                          pm(r["NT_mean"], r["NT_std"]), pm(r["PL_mean"], r["PL_std"])]
            print("| %s | %s | %s |" % (NAMES.get(sc, sc), m, " | ".join(cells)))
    trials = sorted({r["trials"] for r in runs})
    print("\nTrials per configuration: %s. MD: minimum surface clearance (centre distance - 0.6 m)."
          % ",".join(map(str, trials)))
    if args.extras:
        print("\n| Env | Method | Peds | nominal | contingency | braking | N rate | B rate |"
              " violation | bound | intimate | ms/cycle | p99 ms |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for r in runs:
            print("| %s | %s | %d | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
                NAMES.get(r["scenario"], r["scenario"]), r["method"], r["peds"],
                num(r["frac_nominal"]), num(r["frac_contingency"]), num(r["frac_braking"]),
                num(r["N_rate"]), num(r["B_rate"]), num(r["violation_rate"]), num(r["bound"]),
                num(r["intimate_frac"]), num(r["cycle_ms_mean"]), num(r["cycle_ms_p99"])))
    return 0


if __name__ == "__main__":
    sys.exit(main())
