#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The tables of docs/results.md, "Route guidance": `coconav` and `coconav-oracle` with the route
# guidance of the MPC reference (the composition) and without it (guidance.enabled=0, the
# composition before it), robot-blind and robot-aware, 12 pedestrians, the three flows, in the
# open scene and in the walled corridor (--side-walls), on two seed sets that were not used to
# choose it (11000-11039 and 5000-5039 by default).
# Writes results/guidance/seed<S>/{open,corridor}/lever<i>_<mode>.json and prints one Markdown
# table per seed and scene.
# Usage: scripts/guidance.sh [build-dir]  (env SEEDS, default "11000 5000"; TRIALS, default 40;
# THREADS, default 2). About 4 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-${COCONAV_BUILD_DIR:-build/release}}"
app="$build/examples/coconav_crowdnav"
[ -x "$app" ] || { echo "build $app first (scripts/demo.sh builds it)" >&2; exit 2; }
seeds="${SEEDS:-11000 5000}"
trials="${TRIALS:-40}"
threads="${THREADS:-2}"
# shellcheck source=scripts/table_rows.sh
. scripts/table_rows.sh
for seed in $seeds; do
  for scene in open corridor; do
    extra=""
    [ "$scene" = corridor ] && extra="--side-walls"
    rows=()
    for method in coconav coconav-oracle; do
      rows+=("$method without guidance|$method|guidance.enabled=0|$extra")
      rows+=("$method|$method||$extra")
    done
    out="results/guidance/seed$seed/$scene"
    run_table_rows "$app" "$out" "$seed" "$trials" "$threads" "${rows[@]}"
    echo "seeds $seed-$((seed + trials - 1)), $scene scene:"
    /usr/bin/python3 scripts/make_lever_table.py "$out" | tee "$out/table.md"
  done
done
