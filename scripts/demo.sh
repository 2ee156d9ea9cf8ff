#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Builds CoCoNav (Release) and runs the main demo: a reduced Table I of the paper (three crowd
# flows at 4 and 12 pedestrians, CoCoNav against the baselines) in the project's own simulator,
# the same at 12 pedestrians in the walled corridor, writing Markdown tables and figures to
# results/demo/. Installs missing Debian packages first.
# Usage: scripts/demo.sh     (build dir: build/release, shared with scripts/test.sh;
#                            COCONAV_DEMO_OUT=<dir> writes elsewhere than results/demo)
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install_deps.sh python3-matplotlib python3-numpy
std="${COCONAV_CXX_STANDARD:-17}"
# shellcheck source=scripts/build_config.sh
. scripts/build_config.sh   # the build directory and cache settings of scripts/test.sh
jobs="${COCONAV_JOBS:-2}"
coconav_configure
cmake --build "$build" -j "$jobs" --target coconav_crowdnav quickstart
out="${COCONAV_DEMO_OUT:-results/demo}"
mkdir -p "$out/figures"
echo "== quickstart: one robot, four constant-velocity pedestrians =="
qs="$out/quickstart.txt"
qs_rc=0
"$build/examples/quickstart" >"$qs" || qs_rc=$?
sed -n '1,/^$/p' "$qs"             # what each column means
echo "  ... ($(grep -c '^k=' "$qs") cycles in all: $qs)"
tail -n 13 "$qs"                   # the last cycles, the ledger and its reading
[ "$qs_rc" -eq 0 ] || { echo "quickstart failed (exit $qs_rc)" >&2; exit "$qs_rc"; }
echo "== reduced Table I (3 flows x {4,12} pedestrians x all methods x 3 trials) =="
"$build/examples/coconav_crowdnav" --scenario all --peds 4,12 --trials 3 --seed 1000 \
  --method all --threads "$jobs" --json "$out/table1.json" --csv "$out/table1.csv"
/usr/bin/python3 scripts/make_table.py "$out/table1.json" --extras --reading > "$out/table1.md"
echo "== the same at 12 pedestrians in the walled corridor (--side-walls): through the crowd =="
# In the open scene nothing stops a robot from walking around the crowd area, and the composition
# does (docs/results.md, "Side walls"); in the corridor it has to go through the crowd.
"$build/examples/coconav_crowdnav" --scenario all --peds 12 --trials 3 --seed 1000 --side-walls \
  --method coconav,coconav-paper,coconav-oracle,mppi,acp-mpc,st-planner --threads "$jobs" \
  --json "$out/table1_walls.json" --quiet
/usr/bin/python3 scripts/make_table.py "$out/table1_walls.json" --reading > "$out/table1_walls.md"
echo "== figures: unstructured flow, 8 pedestrians, one episode per method (paper Figs. 2-3) =="
rm -f "$out"/figures/*
"$build/examples/coconav_crowdnav" --scenario unstructured --peds 8 --trials 1 --seed 1000 \
  --method coconav,acp-mpc,st-planner,mppi --threads "$jobs" --figures "$out/figures" --quiet
/usr/bin/python3 scripts/plot_figures.py "$out/figures" || echo "figures: plotting failed" >&2
cat "$out/table1.md"
echo
echo "In the walled corridor (the robot's map bounds the crowd area at its sides):"
cat "$out/table1_walls.md"
echo "wrote $out/table1.md, $out/table1_walls.md and figures in $out/figures"
