#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Leave-one-scene-out FDE of the learned predictor with and without its online blend
# (docs/prediction.md, "Online blend"), against constant velocity, over several training
# seeds. Trains the fold weights with Debian's python3-torch (about 4 s per seed), then
# evaluates them with the C++ predictor (coconav_predict_eval).
# Usage: scripts/loo_online_blend.sh [build-dir] [seeds...]   (default seeds 12..21)
# Needs the ETH/UCY folder (COCONAV_ETH_UCY_DIR, default ../shared/data/eth_ucy).
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build/release}"
shift || true
seeds=("$@")
[ ${#seeds[@]} -gt 0 ] || seeds=(12 13 14 15 16 17 18 19 20 21)
data="${COCONAV_ETH_UCY_DIR:-../shared/data/eth_ucy}"
app="$build/examples/coconav_predict_eval"
if [ ! -d "$data" ]; then
  echo "loo_online_blend.sh: no ETH/UCY data in $data (set COCONAV_ETH_UCY_DIR); skipped"
  exit 0
fi
[ -x "$app" ] || { echo "loo_online_blend.sh: build $app first" >&2; exit 1; }
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
for s in "${seeds[@]}"; do
  nice -n 10 /usr/bin/python3 scripts/train_learned_predictor.py loo --seed "$s" \
    --data "$data" --weights-dir "$dir" > /dev/null
done
fde() { "$app" "$@" --json "$dir/out.json" > /dev/null &&
  /usr/bin/python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["scenes"][0]["fde_m"])' \
    "$dir/out.json"; }
echo "FDE change against constant velocity, leave-one-scene-out, learned-network / learned"
# eth_native.txt (the ETH pedestrians on their original time base) with the ETH fold's weights.
for scene in eth hotel zara1 eth_native; do
  [ -f "$data/$scene.txt" ] || continue
  cv=$(fde "$data/$scene.txt" --predictor cv)
  line="$scene (cv FDE $(printf %.3f "$cv") m):"
  for s in "${seeds[@]}"; do
    w="$dir/loo_${scene%_native}_seed$s.txt"
    a=$(fde "$data/$scene.txt" --predictor learned-network --weights "$w")
    b=$(fde "$data/$scene.txt" --predictor learned --weights "$w")
    line="$line $(/usr/bin/python3 -c "import sys; c,a,b=map(float,sys.argv[1:]);
print('%+.2f/%+.2f%%' % (100*(a/c-1), 100*(b/c-1)))" "$cv" "$a" "$b")"
  done
  echo "$line"
done
