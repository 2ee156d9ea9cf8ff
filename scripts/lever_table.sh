#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The lever table of docs/results.md: the `coconav` composition with one lever reverted to the
# paper's Algorithm 1 at a time (or route guidance off, a deployment setting, a measured
# option), on the development seeds 1-20, 12 pedestrians, the three flows, robot-blind and
# robot-aware crowds. Writes
# results/levers/<name>_<mode>.json and prints the Markdown table (scripts/make_lever_table.py).
# Usage: scripts/lever_table.sh [build-dir]  (env TRIALS, default 20; THREADS, default 2;
# SCENE=corridor runs every row in the walled corridor, --side-walls, into results/levers_corridor)
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-${COCONAV_BUILD_DIR:-build/release}}"
app="$build/examples/coconav_crowdnav"
[ -x "$app" ] || { echo "build $app first (scripts/demo.sh builds it)" >&2; exit 2; }
trials="${TRIALS:-20}"
threads="${THREADS:-2}"
scene="${SCENE:-open}"
case "$scene" in
  open) walls="" out=results/levers ;;
  corridor) walls="--side-walls" out=results/levers_corridor ;;
  *) echo "SCENE must be open or corridor" >&2; exit 2 ;;
esac
# name|method|--set overrides (space separated)|extra flags
levers=(
  "coconav|coconav||"
  "stacked score|coconav|score=0|"
  "feedback against q_raw|coconav|feedback=0|"
  "full-horizon pedestrian certificate|coconav|certifier.pedestrian_horizon=0|"
  "no braking continuation|coconav|filter.braking_continuation=0|"
  "continuation required (no weak tier)|coconav|filter.continuation_rule=0|"
  "continuation ends at standstill (hold 0)|coconav|filter.continuation_hold_steps=0|"
  "no obstacle recovery|coconav|certifier.obstacle_recovery=0|"
  "no evasive contingencies|coconav|contingency.include_evasive=0|"
  "fixed CPI integrator gain (K_I = 5 m, paper)|coconav|calibrator.cpi.proportional_k_i=0 calibrator.cpi.k_i=5|"
  "MPC margin buffer 0.1 m|coconav|mpc.margin_buffer_m=0.1|"
  "no closing-speed margin|coconav|mpc.closing_margin_s=0|"
  "without the clearance set (the three above)|coconav|calibrator.cpi.proportional_k_i=0 calibrator.cpi.k_i=5 mpc.margin_buffer_m=0.1 mpc.closing_margin_s=0|"
  "no route guidance|coconav|guidance.enabled=0|"
  "radius-normalised MPC penalty (0.3 m)|coconav|mpc.radius_weight_scale_m=0.3|"
  "MPC lattice of initial guesses (3 levels, split 4)|coconav|mpc.lattice_levels=3 mpc.lattice_split_steps=4|"
  "evasive continuations|coconav|filter.evasive_continuations=1|"
  "calibrator rate divided by tau (delay exponent 1)|coconav|delay_learning_rate_exponent=1|"
  "no per-pedestrian scales (every scale 1)|coconav|acceleration_scale_s2pm=0|"
  "pedestrian certificate H_c = 2|coconav|certifier.pedestrian_horizon=2|"
  "brake when nothing is certified|coconav|filter.fallback=0|"
  "plain least-violating fallback (walls not first)|coconav|filter.static_obstacles_first=0|"
  "one restart of the MPC|coconav|nominal_restarts=1|"
  "MPC radius cap 1 m (default 5 m)|coconav|mpc.q_cap_m=1|"
  "MPC radius growth cap 0.25 m/s|coconav|mpc.q_cap_rate_mps=0.25|"
  "no goal progress in the contingency ranking (w 0)|coconav|contingency.w_progress=0|"
  "cruise 0.6 m/s|coconav|desired_speed_mps=0.6|"
  "continuous deployment|coconav||--continuous"
)
# shellcheck source=scripts/table_rows.sh
. scripts/table_rows.sh
rows=()
for entry in "${levers[@]}"; do rows+=("$entry${walls:+ $walls}"); done
run_table_rows "$app" "$out" 1 "$trials" "$threads" "${rows[@]}"
/usr/bin/python3 scripts/make_lever_table.py "$out"
