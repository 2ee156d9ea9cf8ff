#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The table of docs/results.md, "How good must the forecasts be": `coconav-oracle` with a
# fraction f of constant velocity's forecast error (--set oracle_error_fraction=f: forecast =
# truth + f (constant velocity - truth)), with and without the MPC's lattice of initial guesses,
# in the walled corridor, robot-blind crowds (where the oracle is exact), 12 pedestrians, the
# three flows. Writes results/forecast_quality/f<f>[_lattice].json and prints the Markdown table.
# Usage: scripts/forecast_quality.sh [build-dir]  (env SEED, default 11000; TRIALS, default 40;
# THREADS, default 2). About 2 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-${COCONAV_BUILD_DIR:-build/release}}"
app="$build/examples/coconav_crowdnav"
[ -x "$app" ] || { echo "build $app first (scripts/demo.sh builds it)" >&2; exit 2; }
seed="${SEED:-11000}"
trials="${TRIALS:-40}"
threads="${THREADS:-2}"
out=results/forecast_quality
mkdir -p "$out"
files=()
for lattice in 0 3; do
  for f in 0 0.1 0.25 0.5 1; do
    name="f${f}"
    [ "$lattice" = 3 ] && name="${name}_lattice"
    "$app" --scenario all --peds 12 --trials "$trials" --seed "$seed" --method coconav-oracle \
      --side-walls --threads "$threads" --quiet --set "oracle_error_fraction=$f" \
      --set "mpc.lattice_levels=$lattice" --set mpc.lattice_split_steps=4 \
      --json "$out/$name.json" >/dev/null
    files+=("$out/$name.json")
  done
done
/usr/bin/python3 - "${files[@]}" <<'PY' | tee "$out/table.md"
import json, os, sys
flows = ["opposing", "intersecting", "unstructured"]
def pct(v):
    return f"{100 * v:.0f}%"
def trio(runs, key, fmt):
    return "/".join(fmt(runs[f][key]) for f in flows)
print("| f | MPC lattice | SR | CR | CR_active | q_eff median, tau 1/6/12 (m) "
      "| error p90, tau 1/6/12 (m) |")
print("|---|---|---|---|---|---|---|")
for path in sys.argv[1:]:
    name = os.path.basename(path)[:-5]
    runs = {r["scenario"]: r for r in json.load(open(path))["runs"]}
    f = name.split("_")[0][1:]
    lat = "yes" if name.endswith("_lattice") else "no"
    def taus(key):
        # mean over the three flows of the per-flow values at tau = 1, H/2, H
        vals = [sum(runs[fl][key][i] for fl in flows) / 3 for i in range(3)]
        return "/".join(f"{v:.2f}" for v in vals)
    print(f"| {f} | {lat} | {trio(runs, 'SR', pct)} | {trio(runs, 'CR', pct)} "
          f"| {trio(runs, 'CR_active', pct)} | {taus('q_eff_median')} | {taus('err_p90')} |")
PY
