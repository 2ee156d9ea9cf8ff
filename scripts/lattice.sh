#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The table of docs/results.md, "Lattice of initial guesses": `coconav` and `coconav-oracle`
# with and without the MPC's lattice of initial guesses (SoftMpcConfig::lattice_levels 3,
# lattice_split_steps 4), in the open scene and in the walled corridor, robot-blind and
# robot-aware, 12 pedestrians, the three flows, on seeds not used to choose the lattice.
# Writes results/lattice/lever<i>_<mode>.json and prints the Markdown table.
# Usage: scripts/lattice.sh [build-dir]  (env SEED, default 11000; TRIALS, default 40;
# THREADS, default 2). About 3 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-${COCONAV_BUILD_DIR:-build/release}}"
app="$build/examples/coconav_crowdnav"
[ -x "$app" ] || { echo "build $app first (scripts/demo.sh builds it)" >&2; exit 2; }
seed="${SEED:-11000}"
trials="${TRIALS:-40}"
threads="${THREADS:-2}"
lattice="mpc.lattice_levels=3 mpc.lattice_split_steps=4"
rows=(
  "coconav, open scene|coconav||"
  "coconav + lattice, open scene|coconav|$lattice|"
  "coconav-oracle, open scene|coconav-oracle||"
  "coconav-oracle + lattice, open scene|coconav-oracle|$lattice|"
  "coconav, corridor|coconav||--side-walls"
  "coconav + lattice, corridor|coconav|$lattice|--side-walls"
  "coconav-oracle, corridor|coconav-oracle||--side-walls"
  "coconav-oracle + lattice, corridor|coconav-oracle|$lattice|--side-walls"
)
# shellcheck source=scripts/table_rows.sh
. scripts/table_rows.sh
run_table_rows "$app" results/lattice "$seed" "$trials" "$threads" "${rows[@]}"
/usr/bin/python3 scripts/make_lever_table.py results/lattice | tee results/lattice/table.md
