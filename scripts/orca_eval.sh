#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Table I with the ORCA pedestrians (`--crowd orca`; docs/evaluation.md, "Crowd models"): the
# open scene and the walled corridor, robot-blind and robot-aware crowds, 3 flows x {4, 8, 12}
# pedestrians x all methods x 10 trials (seeds 1000-1009), with the goal and dominance tables.
# Writes results/orca/*.json, *.md (numbers: docs/results.md, "A second crowd model: ORCA").
# Usage: scripts/orca_eval.sh [build-dir]   (env COCONAV_THREADS, default 2; COCONAV_SEED, 1000;
#        COCONAV_TRIALS, 10)
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-${COCONAV_BUILD_DIR:-build/release}}"
threads="${COCONAV_THREADS:-2}"
seed="${COCONAV_SEED:-1000}"
trials="${COCONAV_TRIALS:-10}"
app="$build/examples/coconav_crowdnav"
[ -x "$app" ] || { echo "build $app first (scripts/demo.sh builds it)" >&2; exit 2; }
out=results/orca
mkdir -p "$out"
for scene in open walls; do
  for mode in blind aware; do
    flags=(--crowd orca)
    [ "$scene" = walls ] && flags+=(--side-walls)
    aware=()
    [ "$mode" = aware ] && flags+=(--robot-aware) && aware=(--aware)
    name="table1_${mode}_${scene}"
    echo "== ORCA crowd: Table I, $scene scene, $mode (seed $seed, $trials trials) =="
    "$app" --scenario all --peds 4,8,12 --trials "$trials" --seed "$seed" --method all \
      "${flags[@]}" --threads "$threads" --json "$out/$name.json" --quiet > /dev/null
    /usr/bin/python3 scripts/make_table.py "$out/$name.json" --extras > "$out/$name.md"
    /usr/bin/python3 scripts/make_goal_table.py "$out/$name.json" "${aware[@]}" \
      > "$out/goals_${mode}_${scene}.md"
  done
done
echo "wrote $out"
