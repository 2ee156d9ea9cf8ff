#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Feasibility references in the walled corridor and the open scene (docs/results.md, "Can the
# corridor be crossed"): the clairvoyant search (search-oracle, 4 s), the same with the 2.4 s
# forecast horizon (search-oracle-h12) and with constant-velocity extrapolations of the true
# current velocities (search-cv), beside coconav and coconav-oracle, 12 pedestrians, both crowd
# modes. About 6 minutes on 2 cores. Usage: scripts/search_reference.sh [SEED] [TRIALS]
# With TRACKED=1 it runs the same search against the library's predictors on the observed
# tracks instead (search-cvp, search-sf, search-hm; files *_tracked.json, about 8 minutes).
set -euo pipefail
cd "$(dirname "$0")/.."
seed="${1:-11000}"
trials="${2:-40}"
app=build/release/examples/coconav_crowdnav
[ -x "$app" ] || { echo "build first: cmake --build build/release --target coconav_crowdnav" >&2; exit 1; }
out="results/search/seed${seed}"
mkdir -p "$out"
methods=search-oracle,search-oracle-h12,search-cv,coconav,coconav-oracle
suffix=""
if [ "${TRACKED:-0}" = 1 ]; then
  methods=search-cvp,search-sf,search-hm
  suffix="_tracked"
fi
for scene in corridor open; do
  walls=()
  [ "$scene" = corridor ] && walls=(--side-walls)
  for crowd in blind aware; do
    aware=()
    [ "$crowd" = aware ] && aware=(--robot-aware)
    "$app" --scenario all --peds 12 --trials "$trials" --seed "$seed" --method "$methods" \
      --threads 2 --quiet "${walls[@]}" "${aware[@]}" --json "$out/${scene}_${crowd}${suffix}.json" \
      > "$out/${scene}_${crowd}${suffix}.txt"
  done
done
echo "wrote $out"
