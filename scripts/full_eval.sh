#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The full closed-loop evaluation in the layouts of the paper's Tables I-IV, plus an ETH/UCY
# crowd replay. Writes results/full/*.json, *.md (see docs/results.md for the numbers).
#   Table I:   3 flows x {4, 8, 12} pedestrians x all ten methods x 10 trials (seeds 1000-1009),
#              robot-blind and robot-aware crowds, then the CoCoNav presets (and the predictor
#              variants coconav-sf, coconav-learned) as continuous deployments (--continuous)
#   Table II:  calibration error |s - q| at h = 1, 6, 12 under the distribution shift (--shift),
#              unstructured flow, 8 pedestrians: ACI (finite frames only), P-control, CPI
#   Table III: same runs: ACP-MPC, P-control MPC, CPI-MPC (SR, MD, CR, NT, PL)
#   Table IV:  same runs: Quasi-hard, Soft-only, CPI-MPC (MD, NT, PL)
#   Corridor:  Table I again with --side-walls (the robot has to traverse the crowd; section
#              "Side walls" of docs/results.md), both crowd modes
#   Replay:    eth_native, hotel, zara1 (skipped when the data directory is absent)
# Usage: scripts/full_eval.sh [build-dir]   (env COCONAV_THREADS, default 2; COCONAV_SEED, 1000)
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-${COCONAV_BUILD_DIR:-build/release}}"
threads="${COCONAV_THREADS:-2}"
seed="${COCONAV_SEED:-1000}"
app="$build/examples/coconav_crowdnav"
if [ ! -x "$app" ]; then
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DCOCONAV_BUILD_TESTS=OFF \
    -DCOCONAV_BUILD_BENCHMARKS=OFF
  cmake --build "$build" -j "$threads" --target coconav_crowdnav
fi
out=results/full
mkdir -p "$out/shift_figures"
echo "== Table I: 3 flows x 4/8/12 pedestrians x all methods x 10 trials (seed $seed) =="
"$app" --scenario all --peds 4,8,12 --trials 10 --seed "$seed" --method all \
  --threads "$threads" --json "$out/table1.json" --csv "$out/table1.csv" --quiet
/usr/bin/python3 scripts/make_table.py "$out/table1.json" --extras > "$out/table1.md"
echo "== Table I, robot-aware crowds =="
"$app" --scenario all --peds 4,8,12 --trials 10 --seed "$seed" --method all --robot-aware \
  --threads "$threads" --json "$out/table1_aware.json" --csv "$out/table1_aware.csv" --quiet
/usr/bin/python3 scripts/make_table.py "$out/table1_aware.json" --extras > "$out/table1_aware.md"
presets=coconav,coconav-paper,coconav-oracle,coconav-sf,coconav-learned
for mode in blind aware; do
  flag=""
  [ "$mode" = aware ] && flag="--robot-aware"
  name=table1_continuous
  [ "$mode" = aware ] && name=table1_aware_continuous
  echo "== Table I, CoCoNav presets as continuous deployments ($mode) =="
  "$app" --scenario all --peds 4,8,12 --trials 10 --seed "$seed" --method "$presets" $flag \
    --continuous --threads "$threads" --json "$out/$name.json" --quiet
  /usr/bin/python3 scripts/make_table.py "$out/$name.json" > "$out/$name.md"
done
/usr/bin/python3 scripts/make_goal_table.py "$out/table1.json" > "$out/goals_blind.md"
/usr/bin/python3 scripts/make_goal_table.py "$out/table1_aware.json" --aware > "$out/goals_aware.md"
/usr/bin/python3 scripts/make_goal_table.py "$out/table1_continuous.json" \
  > "$out/goals_blind_continuous.md"
/usr/bin/python3 scripts/make_goal_table.py "$out/table1_aware_continuous.json" --aware \
  > "$out/goals_aware_continuous.md"
for mode in blind aware; do
  flags=(--side-walls)
  name=table1_walls
  [ "$mode" = aware ] && flags+=(--robot-aware) && name=table1_aware_walls
  echo "== Table I in the walled corridor ($mode) =="
  "$app" --scenario all --peds 4,8,12 --trials 10 --seed "$seed" --method all "${flags[@]}" \
    --threads "$threads" --json "$out/$name.json" --quiet
  /usr/bin/python3 scripts/make_table.py "$out/$name.json" --extras > "$out/$name.md"
done
/usr/bin/python3 scripts/make_goal_table.py "$out/table1_walls.json" > "$out/goals_blind_walls.md"
/usr/bin/python3 scripts/make_goal_table.py "$out/table1_aware_walls.json" --aware \
  > "$out/goals_aware_walls.md"
echo "== Tables II-IV: unstructured flow, 8 pedestrians, distribution shift, 10 trials =="
"$app" --scenario unstructured --peds 8 --trials 10 --seed "$seed" --shift \
  --method acp-mpc,pcontrol-mpc,aci-mpc,coconav-paper,coconav,coconav-oracle,soft-only,quasi-hard \
  --threads "$threads" --json "$out/shift.json" --figures "$out/shift_figures" --quiet
/usr/bin/python3 scripts/make_ablation_tables.py "$out/shift.json" "$out/shift_figures" \
  > "$out/tables234.md"
data="${COCONAV_ETH_UCY_DIR:-../shared/data/eth_ucy}"
files=""
for f in eth_native.txt hotel.txt zara1.txt; do
  [ -f "$data/$f" ] && files="${files:+$files,}$data/$f"
done
if [ -n "$files" ]; then
  echo "== ETH/UCY replay: $files, all methods, 5 trials =="
  "$app" --replay "$files" --trials 5 --seed "$seed" --method all --threads "$threads" \
    --json "$out/replay.json" --quiet
  /usr/bin/python3 scripts/make_table.py "$out/replay.json" --extras > "$out/replay.md"
else
  echo "ETH/UCY data not found in $data: replay skipped"
fi
cat "$out/table1.md" "$out/tables234.md"
echo "wrote $out/"
