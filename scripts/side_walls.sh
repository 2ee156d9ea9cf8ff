#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Table I in the scene whose side edges are walls of the robot's map (`--side-walls`): the robot
# has to traverse the crowd area instead of walking around it (docs/evaluation.md, "Side walls";
# docs/results.md, "Side walls"). Then, for `coconav` and `coconav-oracle` at 12 pedestrians,
# per-episode traces of the open and the walled scene, read by scripts/progress_anatomy.py
# (its "outside" column counts the episodes that left the area sideways).
# Writes results/side_walls/{table1,table1_aware}.{json,md}, goals_*.md, anatomy.md.
# Usage: scripts/side_walls.sh [build-dir]
#   env COCONAV_THREADS (default 2), COCONAV_SEED (default 11000), COCONAV_TRIALS (default 20)
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-${COCONAV_BUILD_DIR:-build/release}}"
threads="${COCONAV_THREADS:-2}"
seed="${COCONAV_SEED:-11000}"
trials="${COCONAV_TRIALS:-20}"
app="$build/examples/coconav_crowdnav"
[ -x "$app" ] || { echo "build $app first (scripts/demo.sh builds it)" >&2; exit 2; }
out=results/side_walls
mkdir -p "$out"
for mode in blind aware; do
  name=table1
  flags=(--side-walls)
  [ "$mode" = aware ] && name=table1_aware && flags+=(--robot-aware)
  echo "== Table I with side walls ($mode): 4/8/12 pedestrians, all methods, $trials trials (seed $seed)"
  "$app" --scenario all --peds 4,8,12 --trials "$trials" --seed "$seed" --method all \
    --threads "$threads" --quiet "${flags[@]}" --json "$out/$name.json" >/dev/null
  /usr/bin/python3 scripts/make_table.py "$out/$name.json" --extras >"$out/$name.md"
  aware=()
  [ "$mode" = aware ] && aware=(--aware)
  /usr/bin/python3 scripts/make_goal_table.py "$out/$name.json" "${aware[@]}" >"$out/goals_$mode.md"
done
echo "== traces: coconav and coconav-oracle, 12 pedestrians, open and walled scene"
for scene in open walls; do
  dir="$out/traces_$scene"
  rm -rf "$dir" && mkdir -p "$dir"
  flags=()
  [ "$scene" = walls ] && flags+=(--side-walls)
  "$app" --scenario all --peds 12 --trials "$trials" --seed "$seed" \
    --method coconav,coconav-oracle --threads "$threads" --quiet "${flags[@]}" \
    --figures "$dir" --json "$dir.json" >/dev/null
done
/usr/bin/python3 scripts/progress_anatomy.py "$out/traces_open" "$out/traces_walls" >"$out/anatomy.md"
cat "$out/anatomy.md"
echo "wrote $out/"
