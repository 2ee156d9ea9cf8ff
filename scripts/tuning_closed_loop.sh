#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# One-at-a-time closed-loop sweep of the certificate and MPC parameters of `coconav` around the
# evaluation defaults (docs/tuning.md, "Closed loop"): d_safe, epsilon, the MPC pedestrian weight
# and the MPC margin buffer, on the three flows at 8 and 12 robot-blind pedestrians, on the
# DEVELOPMENT seeds (1..TRIALS; the reported evaluation uses seeds 1000+).
# Prints two Markdown tables: pooled metrics per setting, and SR / CR per flow and density.
# Usage: scripts/tuning_closed_loop.sh [BUILD_DIR]   (needs coconav_crowdnav built)
# Environment: TRIALS (default 20), THREADS (default 2), PEDS (default 8,12).
set -euo pipefail
cd "$(dirname "$0")/.."
B="${1:-build/release}/examples/coconav_crowdnav"
[ -x "$B" ] || { echo "coconav_crowdnav not found at $B (pass the build directory)" >&2; exit 2; }
TRIALS="${TRIALS:-20}"
THREADS="${THREADS:-2}"
PEDS="${PEDS:-8,12}"
PY=/usr/bin/python3
[ -x "$PY" ] || PY=python3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
n=0
labels=()

run() { # label --set ... (nothing for the defaults)
  local label="$1"; shift
  local sets=()
  for kv in "$@"; do sets+=(--set "$kv"); done
  n=$((n + 1))
  labels+=("$label")
  "$B" --method coconav --scenario all --peds "$PEDS" --seed 1 --trials "$TRIALS" \
    --threads "$THREADS" --quiet ${sets[@]+"${sets[@]}"} --json "$tmp/run_$n.json" > /dev/null
  printf '%s\n' "$label" > "$tmp/run_$n.label"
}

start=$(date +%s)
run "defaults (d_safe 0.1, ε 0.02, w_ped 2000, buffer 0.1)"
run "d_safe = 0.05" certifier.d_safe_m=0.05
run "d_safe = 0.2" certifier.d_safe_m=0.2
run "d_safe = 0.3" certifier.d_safe_m=0.3
run "ε = 0" certifier.epsilon_m=0
run "ε = 0.1" certifier.epsilon_m=0.1
run "ε = 0.2 (≈ v_rel·Δt/2)" certifier.epsilon_m=0.2
run "w_ped ×0.1 (200)" mpc.weights.pedestrian=200
run "w_ped ×10 (20000)" mpc.weights.pedestrian=20000
run "w_ped ×100 (200000)" mpc.weights.pedestrian=200000
run "buffer = 0" mpc.margin_buffer_m=0
run "buffer = 0.3" mpc.margin_buffer_m=0.3
run "loosest: d_safe 0, ε 0" certifier.d_safe_m=0 certifier.epsilon_m=0
end=$(date +%s)

"$PY" - "$tmp" "$n" "$TRIALS" "$PEDS" "$((end - start))" <<'PY'
import json, sys
tmp, n, trials, peds, secs = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4], sys.argv[5]
flows = ("opposing", "intersecting", "unstructured")
short = {"opposing": "opp", "intersecting": "int", "unstructured": "uns"}
def pct(x): return f"{100 * x:.0f}%"
rows, cells, base = [], [], None
for i in range(1, n + 1):
    label = open(f"{tmp}/run_{i}.label").read().strip()
    eps = json.load(open(f"{tmp}/run_{i}.json"))["episodes"]
    m = len(eps)
    steps = sum(e["steps"] for e in eps)
    modes = [sum(e["mode_counts"][k] for e in eps) / steps for k in range(4)]
    by_key = {(e["scenario"], e["peds"], e["seed"]): e for e in eps}
    if base is None:
        base = by_key  # run 1 = the defaults: paired comparison on the same crowds
    gone = sum(1 for k, e in base.items() if e["collision"] and not by_key[k]["collision"])
    new = sum(1 for k, e in base.items() if by_key[k]["collision"] and not e["collision"])
    succ = [e for e in eps if e["success"]]
    nt = sum(e["time_s"] for e in succ) / len(succ) if succ else None
    rows.append((label, sum(e["success"] for e in eps) / m, sum(e["collision"] for e in eps) / m,
                 sum(e["timeout"] for e in eps) / m, nt,
                 sum(e["path_length_m"] for e in eps) / m,
                 sum(e["min_clearance_m"] for e in eps) / m,
                 modes[0], modes[1], modes[2], sum(e["no_cert_steps"] for e in eps) / steps,
                 gone, new, m))
    per = {}
    for e in eps:
        per.setdefault((e["scenario"], e["peds"]), []).append(e)
    cells.append((label, per))
print(f"Pooled over {rows[0][-1]} episodes per setting (3 flows x peds {peds} x seeds 1-{trials}); "
      f"sweep wall time {secs} s.")
print()
print("| setting | SR | CR | colliding episodes vs defaults (−/+) | timeouts | NT [s] (successes) "
      "| distance driven [m] | MD [m] | nominal | contingency | brake | N rate |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for r in rows:
    nt = f"{r[4]:.1f}" if r[4] is not None else "–"
    print(f"| {r[0]} | {pct(r[1])} | {pct(r[2])} | −{r[11]} / +{r[12]} | {pct(r[3])} | {nt} "
          f"| {r[5]:.1f} | {r[6]:.2f} | {r[7]:.3f} | {r[8]:.3f} | {r[9]:.3f} | {r[10]:.3f} |")
print()
keys = [(f, int(p)) for p in peds.split(",") for f in flows]
print("| setting | " + " | ".join(f"{short[f]} {p}" for f, p in keys) + " |")
print("|---|" + "---|" * len(keys))
for label, per in cells:
    out = []
    for k in keys:
        es = per.get(k, [])
        if not es:
            out.append("–")
            continue
        out.append(f"{pct(sum(e['success'] for e in es) / len(es))} / "
                   f"{pct(sum(e['collision'] for e in es) / len(es))}")
    print(f"| {label} | " + " | ".join(out) + " |")
print()
print("Second table: SR / CR per flow and pedestrian count. \"−a / +b\": episodes that collide "
      "with the defaults but not with the setting / with the setting but not with the defaults "
      "(same seeds, hence the same robot-blind crowds).")
PY
