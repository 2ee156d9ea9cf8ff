#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The table of docs/results.md, "How good must the forecasts be": `coconav-oracle` with a
# fraction f of constant velocity's forecast error (--set oracle_error_fraction=f: forecast =
# truth + f (constant velocity - truth)), with and without the MPC's lattice of initial guesses,
# and with the CPI integrator off (calibrator.cpi.k_i=0), in the walled corridor, robot-blind
# crowds (where the oracle is exact), 12 pedestrians, the three flows. Writes
# results/forecast_quality/f<f>_lattice<L>_ki<K>.json and prints the Markdown table.
# Usage: scripts/forecast_quality.sh [build-dir]  (env SEED, default 11000; TRIALS, default 40;
# THREADS, default 2). About 2.5 minutes on 2 cores.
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
# f|MPC lattice levels|CPI integrator gain K_I (m)
rows=(0\|0\|5 0.1\|0\|5 0.25\|0\|5 0.5\|0\|5 1\|0\|5
  0\|3\|5 0.1\|3\|5 0.25\|3\|5 0.5\|3\|5 1\|3\|5
  0.1\|0\|0 0.25\|0\|0 1\|0\|0)
for row in "${rows[@]}"; do
  IFS='|' read -r f lattice ki <<<"$row"
  name="f${f}_lattice${lattice}_ki${ki}"
  "$app" --scenario all --peds 12 --trials "$trials" --seed "$seed" --method coconav-oracle \
    --side-walls --threads "$threads" --quiet --set "oracle_error_fraction=$f" \
    --set "mpc.lattice_levels=$lattice" --set mpc.lattice_split_steps=4 \
    --set "calibrator.cpi.k_i=$ki" --json "$out/$name.json" >/dev/null
  files+=("$out/$name.json")
done
/usr/bin/python3 - "${files[@]}" <<'PY' | tee "$out/table.md"
import json, os, sys
flows = ["opposing", "intersecting", "unstructured"]
def pct(v):
    return f"{100 * v:.0f}%"
def trio(runs, key, fmt):
    return "/".join(fmt(runs[f][key]) for f in flows)
print("| f | MPC lattice | CPI K_I (m) | SR | CR | CR_active | q_eff median, tau 1/6/12 (m) "
      "| error p90, tau 1/6/12 (m) |")
print("|---|---|---|---|---|---|---|---|")
for path in sys.argv[1:]:
    name = os.path.basename(path)[:-5]
    runs = {r["scenario"]: r for r in json.load(open(path))["runs"]}
    parts = name.split("_")
    f = parts[0][1:]
    lat = "no" if parts[1] == "lattice0" else "yes"
    ki = parts[2][2:]
    def taus(key):
        # mean over the three flows of the per-flow values at tau = 1, H/2, H
        vals = [sum(runs[fl][key][i] for fl in flows) / 3 for i in range(3)]
        return "/".join(f"{v:.2f}" for v in vals)
    print(f"| {f} | {lat} | {ki} | {trio(runs, 'SR', pct)} | {trio(runs, 'CR', pct)} "
          f"| {trio(runs, 'CR_active', pct)} | {taus('q_eff_median')} | {taus('err_p90')} |")
PY
