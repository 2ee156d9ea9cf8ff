#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Speed against safety (docs/results.md, "Speed against safety"): how far each planner's
# success and travel time move against its collision rate when its one boldness knob moves.
# `coconav` with the MPC's largest planning radius mpc.q_cap_m and with calibrators whose
# radii sit closer to the score quantile, `coconav-oracle` (exact forecasts in robot-blind
# crowds) with the MPC's margin above d_safe, and the baselines at their defaults. 12 pedestrians, the three flows, robot-blind and robot-aware crowds, seeds
# 11000-11039 (no choice of the composition was made on them). Writes
# results/frontier/lever<i>_<mode>.json and prints the Markdown table
# (scripts/make_lever_table.py).
# Usage: scripts/frontier.sh [build-dir]  (env TRIALS, default 40; SEED, default 11000;
# THREADS, default 2)
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-${COCONAV_BUILD_DIR:-build/release}}"
app="$build/examples/coconav_crowdnav"
[ -x "$app" ] || { echo "build $app first (scripts/demo.sh builds it)" >&2; exit 2; }
trials="${TRIALS:-40}"
seed="${SEED:-11000}"
threads="${THREADS:-2}"
# name|method|--set overrides (space separated)|extra flags
rows=(
  "coconav, q_cap 1.5 m|coconav|mpc.q_cap_m=1.5|"
  "coconav, q_cap 2.5 m|coconav|mpc.q_cap_m=2.5|"
  "coconav, q_cap 3.5 m|coconav|mpc.q_cap_m=3.5|"
  "coconav (q_cap 5 m)|coconav||"
  "coconav, q_cap 7 m|coconav|mpc.q_cap_m=7|"
  "coconav, CPI learning rate 0.1|coconav|calibrator.cpi.learning_rate=0.1|"
  "coconav, quantile tracker|coconav|calibrator.method=1|"
  "coconav, quantile tracker, delta 0.02|coconav|calibrator.method=1 calibrator.alpha=0.02|"
  "coconav, ACI|coconav|calibrator.method=2|"
  "coconav-oracle (margin 0.1 m)|coconav-oracle||"
  "coconav-oracle, margin 0.5 m|coconav-oracle|mpc.margin_buffer_m=0.5|"
  "coconav-oracle, margin 1.0 m|coconav-oracle|mpc.margin_buffer_m=1.0|"
  "coconav-oracle, margin 1.5 m|coconav-oracle|mpc.margin_buffer_m=1.5|"
  "coconav-paper|coconav-paper||"
  "mppi|mppi||"
  "acp-mpc|acp-mpc||"
  "st-planner|st-planner||"
)
# shellcheck source=scripts/table_rows.sh
. scripts/table_rows.sh
run_table_rows "$app" results/frontier "$seed" "$trials" "$threads" "${rows[@]}"
/usr/bin/python3 scripts/make_lever_table.py results/frontier
