#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The tables of docs/results.md, "Clearance with good forecasts": `coconav`, `coconav-hm` and
# `coconav-oracle` with and without the clearance set (a scale-relative CPI integrator gain,
# the MPC's lattice of initial guesses, a 0.5 m margin buffer and a 1 s closing-speed margin),
# open scene, robot-blind and robot-aware, 12 pedestrians, the three flows, on two seed sets
# that were not used to choose the set (11000-11039 and 5000-5039 by default).
# Writes results/clearance/seed<S>/lever<i>_<mode>.json and prints one Markdown table per seed.
# Usage: scripts/clearance.sh [build-dir]  (env SEEDS, default "11000 5000"; TRIALS, default
# 40; THREADS, default 2). About 4 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-${COCONAV_BUILD_DIR:-build/release}}"
app="$build/examples/coconav_crowdnav"
[ -x "$app" ] || { echo "build $app first (scripts/demo.sh builds it)" >&2; exit 2; }
seeds="${SEEDS:-11000 5000}"
trials="${TRIALS:-40}"
threads="${THREADS:-2}"
clearance="calibrator.cpi.proportional_k_i=1 calibrator.cpi.k_i=1 mpc.lattice_levels=3"
clearance="$clearance mpc.lattice_split_steps=4 mpc.margin_buffer_m=0.5 mpc.closing_margin_s=1"
rows=(
  "coconav|coconav||"
  "coconav + clearance set|coconav|$clearance|"
  "coconav-hm|coconav-hm||"
  "coconav-hm + clearance set|coconav-hm|$clearance|"
  "coconav-oracle|coconav-oracle||"
  "coconav-oracle + clearance set|coconav-oracle|$clearance|"
)
# shellcheck source=scripts/table_rows.sh
. scripts/table_rows.sh
for seed in $seeds; do
  out="results/clearance/seed$seed"
  run_table_rows "$app" "$out" "$seed" "$trials" "$threads" "${rows[@]}"
  echo "seeds $seed-$((seed + trials - 1)):"
  /usr/bin/python3 scripts/make_lever_table.py "$out" | tee "$out/table.md"
done
