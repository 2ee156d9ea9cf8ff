#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Checks of the coconav_predict_eval app (run by ctest, tests/apps.cmake).
#   usage:    bad arguments (no scene, no or unknown --predictor, bad --obs/--pred, a bad --sf,
#             an unreadable scene, a missing weight file) exit with status 2 and one stderr line.
#   protocol: constant velocity from the newest displacement reproduces the benchmark figures
#             (docs/prediction.md): eth 364 windows 1.08/2.28 m, hotel 1197 0.32/0.61, zara1
#             2356 0.43/0.95 (ADE/FDE, two decimals); the social-force predictor's FDE is not
#             above constant velocity's on any scene and the shipped learned weights' FDE is at
#             least 10% below it on eth and hotel; with its online blend (`learned`, the
#             default) it is within 0.5% of constant velocity and 1% of the network alone
#             (`learned-network`) on every scene;
#             the JSON has one entry per scene.
#             Skipped (exit 77) when the ETH/UCY folder is absent.
# Usage: scripts/check_predict_eval_app.sh path/to/coconav_predict_eval usage|protocol [DATA_DIR]
set -euo pipefail
app="${1:?path to coconav_predict_eval}"
mode="${2:?usage or protocol}"
data="${3:-${COCONAV_ETH_UCY_DIR:-$(dirname "$0")/../../shared/data/eth_ucy}}"
[ -x "$app" ] || { echo "not executable: $app" >&2; exit 1; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
fail=0

expect_usage_error() { # description args...
  local what="$1"; shift
  local rc=0
  "$app" "$@" > "$tmp/out" 2> "$tmp/err" || rc=$?
  local lines
  lines=$(wc -l < "$tmp/err")
  if [ "$rc" != 2 ] || [ "$lines" != 1 ]; then
    echo "FAIL $what: exit $rc (want 2), $lines stderr lines (want 1)"
    cat "$tmp/err"
    fail=1
  else
    echo "ok   $what: $(cat "$tmp/err")"
  fi
}

case "$mode" in
  usage)
    printf '0\t1\t0\t0\n10\t1\t0.4\t0\n' > "$tmp/tiny.txt"
    expect_usage_error "no scene" --predictor cv
    expect_usage_error "no predictor" "$tmp/tiny.txt"
    expect_usage_error "unknown predictor" "$tmp/tiny.txt" --predictor kalman
    expect_usage_error "bad --obs" "$tmp/tiny.txt" --predictor cv --obs 1
    expect_usage_error "non-numeric --pred" "$tmp/tiny.txt" --predictor cv --pred x
    expect_usage_error "unknown option" "$tmp/tiny.txt" --predictor cv --frobnicate
    expect_usage_error "bad --sf" "$tmp/tiny.txt" --predictor social-force --sf nope=1
    expect_usage_error "invalid --sf value" "$tmp/tiny.txt" --predictor social-force \
      --sf relaxation_time_s=-1
    expect_usage_error "missing scene file" "$tmp/none.txt" --predictor cv
    expect_usage_error "missing weights" "$tmp/tiny.txt" --predictor learned \
      --weights "$tmp/none.weights"
    head -c 300 "$(dirname "$0")/../data/predictors/learned_mlp.txt" > "$tmp/cut.weights"
    expect_usage_error "truncated weights" "$tmp/tiny.txt" --predictor learned \
      --weights "$tmp/cut.weights"
    # A valid run on a two-frame scene has no window and exits 0.
    if "$app" "$tmp/tiny.txt" --predictor cv > "$tmp/out" 2> "$tmp/err"; then
      echo "ok   tiny scene runs"
    else
      echo "FAIL tiny scene: $(cat "$tmp/err")"; fail=1
    fi
    ;;
  protocol)
    if [ ! -f "$data/eth.txt" ] || [ ! -f "$data/hotel.txt" ] || [ ! -f "$data/zara1.txt" ]; then
      echo "skipped: ETH/UCY data not found in $data (set COCONAV_ETH_UCY_DIR)"
      exit 77
    fi
    scenes=("$data/eth.txt" "$data/hotel.txt" "$data/zara1.txt")
    for p in cv social-force learned learned-network; do
      "$app" "${scenes[@]}" --predictor "$p" --json "$tmp/$p.json" > "$tmp/$p.out"
      cat "$tmp/$p.out"
    done
    # Rows: scene windows ade fde (the last three lines of the table).
    row() { tail -n 3 "$tmp/$1.out" | sed -n "$2p"; }
    want=("364 1.08 2.28" "1197 0.32 0.61" "2356 0.43 0.95")
    for i in 1 2 3; do
      got=$(row cv "$i" | awk '{printf "%d %.2f %.2f", $2, $3, $4}')
      if [ "$got" != "${want[$((i - 1))]}" ]; then
        echo "FAIL cv row $i: got '$got', want '${want[$((i - 1))]}'"; fail=1
      else
        echo "ok   cv row $i: $got"
      fi
      cv_fde=$(row cv "$i" | awk '{print $4}')
      sf_fde=$(row social-force "$i" | awk '{print $4}')
      if awk -v a="$sf_fde" -v b="$cv_fde" 'BEGIN{exit !(a <= b)}'; then
        echo "ok   social-force FDE $sf_fde <= cv $cv_fde"
      else
        echo "FAIL social-force FDE $sf_fde > cv $cv_fde"; fail=1
      fi
      # The online blend (shipped weights) stays within 0.5 % of constant velocity (the
      # network alone is 0.8 % worse on ZARA1) and within 1 % of the network alone (constant
      # velocity is 15-30 % worse on ETH and HOTEL): it follows whichever is better.
      o_fde=$(row learned "$i" | awk '{print $4}')
      n_fde=$(row learned-network "$i" | awk '{print $4}')
      if awk -v o="$o_fde" -v c="$cv_fde" -v n="$n_fde" \
        'BEGIN{exit !(o <= 1.005 * c && o <= 1.01 * n)}'; then
        echo "ok   learned FDE $o_fde: cv $cv_fde, learned-network $n_fde"
      else
        echo "FAIL learned FDE $o_fde: cv $cv_fde, learned-network $n_fde"; fail=1
      fi
      if [ "$i" -le 2 ]; then
        l_fde=$(row learned-network "$i" | awk '{print $4}')
        if awk -v a="$l_fde" -v b="$cv_fde" 'BEGIN{exit !(a <= 0.9 * b)}'; then
          echo "ok   learned-network FDE $l_fde <= 0.9 * cv $cv_fde"
        else
          echo "FAIL learned-network FDE $l_fde > 0.9 * cv $cv_fde"; fail=1
        fi
      fi
    done
    for p in cv social-force learned learned-network; do
      n=$(grep -o '"windows":' "$tmp/$p.json" | wc -l)
      if [ "$n" != 3 ] || ! grep -q "^{\"predictor\":\"$p\"" "$tmp/$p.json"; then
        echo "FAIL $p.json: $(cat "$tmp/$p.json")"; fail=1
      fi
    done
    ;;
  *)
    echo "unknown mode $mode" >&2; exit 1 ;;
esac
exit "$fail"
