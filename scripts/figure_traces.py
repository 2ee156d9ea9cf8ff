# SPDX-License-Identifier: MIT
"""Shared reader of the per-episode traces of `coconav_crowdnav --figures DIR`, for
scripts/progress_anatomy.py and scripts/radius_efficiency.py. Standard library only."""

import csv
import glob
import json
import os
import sys


def episodes(dirs):
    """Yields (directory name, episode record of <stem>_meta.json, rows of <stem>_steps.csv)
    for every episode under each DIR, in file-name order."""
    for d in dirs:
        name = os.path.basename(os.path.normpath(d))
        for meta_path in sorted(glob.glob(os.path.join(d, "*_meta.json"))):
            stem = meta_path[: -len("_meta.json")]
            with open(meta_path) as f:
                ep = json.load(f)["episode"]
            with open(stem + "_steps.csv") as f:
                steps = list(csv.DictReader(f))
            yield name, ep, steps


def run(main, doc):
    """Command-line entry: DIR [DIR ...], usage line from the script's docstring on no
    argument or -h; exits with main's status (2 when no trace was found)."""
    if len(sys.argv) < 2 or sys.argv[1] in ("-h", "--help"):
        print(doc.strip().splitlines()[-1], file=sys.stderr)
        sys.exit(2)
    dirs = sys.argv[1:]
    status = main(dirs)
    if status == 2:
        print(f"no traces (*_meta.json) under {' '.join(dirs)}", file=sys.stderr)
    sys.exit(status)
