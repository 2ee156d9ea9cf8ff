#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Markdown table of scripts/search_reference.sh results: one row per method and crowd mode.

Usage: scripts/make_search_table.py results/search/seed11000 corridor [_tracked]
"""
import json
import sys


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    base, scene = sys.argv[1], sys.argv[2]
    suffix = sys.argv[3] if len(sys.argv) == 4 else ""
    flows = ["opposing", "intersecting", "unstructured"]
    print("| method | crowd | SR opp/int/uns | CR opp/int/uns | CR_active opp/int/uns "
          "| NT (s) opp/int/uns | PL (m) | ms/cycle |")
    print("|---|---|---|---|---|---|---|---|")
    rows = {}
    order = []
    for crowd in ["blind", "aware"]:
        with open(f"{base}/{scene}_{crowd}{suffix}.json", encoding="utf-8") as f:
            runs = json.load(f)["runs"]
        for r in runs:
            key = (r["method"], crowd)
            if key not in rows:
                rows[key] = {}
                order.append(key)
            rows[key][r["scenario"]] = r
    order.sort(key=lambda k: (k[0], k[1] != "blind"))
    for method, crowd in order:
        by = rows[(method, crowd)]
        pct = lambda k: "/".join("%.0f%%" % (100 * by[fl][k]) for fl in flows)
        nt = "/".join("%.0f" % by[fl]["NT_mean"] if by[fl]["NT_mean"] else "-" for fl in flows)
        pls = [by[fl]["PL_mean"] for fl in flows if by[fl]["PL_mean"]]
        pl = "%.0f" % (sum(pls) / len(pls)) if pls else "-"
        ms = sum(by[fl]["cycle_ms_mean"] for fl in flows) / 3
        print(f"| `{method}` | {crowd} | {pct('SR')} | {pct('CR')} | {pct('CR_active')} | {nt} "
              f"| {pl} | {ms:.2f} |")


if __name__ == "__main__":
    main()
