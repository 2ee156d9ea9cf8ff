#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Builds CoCoNav (Release) and runs the main demo: a reduced Table I of the paper (three crowd
# flows at 4 and 12 pedestrians, CoCoNav against the baselines) in the project's own simulator,
# writing a Markdown table and figures to results/demo/. Installs missing Debian packages first.
# Usage: scripts/demo.sh
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install_deps.sh python3-matplotlib python3-numpy
build="${COCONAV_BUILD_DIR:-build/release}"
jobs="${COCONAV_JOBS:-2}"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DCOCONAV_BUILD_TESTS=OFF \
  -DCOCONAV_BUILD_BENCHMARKS=OFF ${COCONAV_CMAKE_ARGS:-}
cmake --build "$build" -j "$jobs" --target coconav_crowdnav quickstart
out=results/demo
mkdir -p "$out/figures"
echo "== quickstart: one robot, four constant-velocity pedestrians =="
"$build/examples/quickstart" | tail -n 12
echo "== reduced Table I (3 flows x {4,12} pedestrians x all methods x 3 trials) =="
"$build/examples/coconav_crowdnav" --scenario all --peds 4,12 --trials 3 --seed 1000 \
  --method all --threads "$jobs" --json "$out/table1.json" --csv "$out/table1.csv"
/usr/bin/python3 scripts/make_table.py "$out/table1.json" --extras > "$out/table1.md"
echo "== figures: unstructured flow, 8 pedestrians, one episode per method (paper Figs. 2-3) =="
rm -f "$out"/figures/*
"$build/examples/coconav_crowdnav" --scenario unstructured --peds 8 --trials 1 --seed 1000 \
  --method coconav,acp-mpc,st-planner,mppi --threads "$jobs" --figures "$out/figures" --quiet
/usr/bin/python3 scripts/plot_figures.py "$out/figures" || echo "figures: plotting failed" >&2
cat "$out/table1.md"
echo "wrote $out/table1.md and figures in $out/figures"
