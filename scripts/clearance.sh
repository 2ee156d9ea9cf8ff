#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The tables of docs/results.md, "Clearance with good forecasts": `coconav`, `coconav-hm` and
# `coconav-oracle` as they are (the composition includes the clearance set: a scale-relative
# CPI integrator gain, a 0.5 m MPC margin buffer and a 1 s closing-speed margin), without it
# (the fixed gain K_I = 5 m, a 0.1 m buffer, no closing margin: the composition before the
# set), and with the MPC's lattice of initial guesses added; open scene, robot-blind and
# robot-aware, 12 pedestrians, the three flows, on two seed sets that were not used to choose
# the set (11000-11039 and 5000-5039 by default).
# Writes results/clearance/seed<S>/lever<i>_<mode>.json and prints one Markdown table per seed.
# Usage: scripts/clearance.sh [build-dir]  (env SEEDS, default "11000 5000"; TRIALS, default
# 40; THREADS, default 2). About 6 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-${COCONAV_BUILD_DIR:-build/release}}"
app="$build/examples/coconav_crowdnav"
[ -x "$app" ] || { echo "build $app first (scripts/demo.sh builds it)" >&2; exit 2; }
seeds="${SEEDS:-11000 5000}"
trials="${TRIALS:-40}"
threads="${THREADS:-2}"
without="calibrator.cpi.proportional_k_i=0 calibrator.cpi.k_i=5 mpc.margin_buffer_m=0.1"
without="$without mpc.closing_margin_s=0"
lattice="mpc.lattice_levels=3 mpc.lattice_split_steps=4"
rows=()
for method in coconav coconav-hm coconav-oracle; do
  rows+=("$method without the clearance set|$method|$without|")
  rows+=("$method|$method||")
  rows+=("$method + lattice|$method|$lattice|")
done
# shellcheck source=scripts/table_rows.sh
. scripts/table_rows.sh
for seed in $seeds; do
  out="results/clearance/seed$seed"
  run_table_rows "$app" "$out" "$seed" "$trials" "$threads" "${rows[@]}"
  echo "seeds $seed-$((seed + trials - 1)):"
  /usr/bin/python3 scripts/make_lever_table.py "$out" | tee "$out/table.md"
done
