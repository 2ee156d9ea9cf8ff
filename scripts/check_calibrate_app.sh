#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Pipes the score column of every ahead = 1 reference trace in tests/data/cpi through the
# coconav_calibrate app and compares its q_raw and covered columns with the reference q and
# covered (1e-12 relative, infinities equal). Also checks that bad arguments exit with status 2.
# Usage: scripts/check_calibrate_app.sh [path/to/coconav_calibrate [path/to/tests/data/cpi]]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
app="${1:-}"
data="${2:-$here/tests/data/cpi}"
if [ -z "$app" ]; then
  for c in "$here"/build*/examples/coconav_calibrate "$here"/build/*/examples/coconav_calibrate; do
    if [ -x "$c" ]; then app="$c"; break; fi
  done
fi
[ -x "$app" ] || { echo "coconav_calibrate not found (pass its path as the first argument)" >&2; exit 1; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

checked=0
exact=0
failed=0
# runs.csv: file,sequence,method,alpha,lr,proportional_lr,T_burnin,Csat,KI,ahead,window_length
while IFS=, read -r file seq method alpha lr prop burnin csat ki ahead wlen; do
  [ "$file" = "file" ] && continue
  [ "$ahead" = "1" ] || continue
  args=(--alpha "$alpha" --lr "$lr")
  case "$method" in
    quantile) args+=(--method pcontrol --window "$burnin") ;;
    quantile_integrator_log) args+=(--method cpi --window "$burnin" --csat "$csat" --ki "$ki") ;;
    aci) args+=(--method aci --burnin "$burnin" --aci-window "$wlen") ;;
    *) echo "unknown method $method in runs.csv" >&2; exit 1 ;;
  esac
  if [ "$method" != "aci" ] && [ "$prop" = "0" ]; then args+=(--no-proportional); fi
  # Feed the whole trace: the score column is not the first one, which exercises the lookup.
  "$app" "${args[@]}" < "$data/$file" > "$tmp/out.csv"
  result="$(awk -F, -v tol=1e-12 '
    function same(a, b,   x, y, d, m) {
      if (a == b) return 2                       # textually identical: bit-exact (%.17g)
      if (a ~ /inf/ || b ~ /inf/) return 0
      x = a + 0; y = b + 0; d = x - y; if (d < 0) d = -d
      m = (x < 0 ? -x : x); if ((y < 0 ? -y : y) > m) m = (y < 0 ? -y : y)
      return d <= tol * m ? 1 : 0
    }
    NR == FNR && FNR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }  # reference header
    FNR == 1 { next }
    NR == FNR { q[$1] = $(col["q"]); cov[$1] = $(col["covered"]); n++; next }
    { m++; s = same($3, q[$1]); if (s == 0 || $5 != cov[$1]) bad++; if (s != 2) inexact++ }
    END { printf "%d %d %d %d\n", n, m, bad + 0, inexact + 0 }' "$data/$file" "$tmp/out.csv")"
  read -r n m bad inexact <<< "$result"
  checked=$((checked + 1))
  if [ "$n" != "$m" ] || [ "$bad" != "0" ]; then
    echo "FAIL $file: $m of $n rows, $bad mismatching" >&2
    failed=$((failed + 1))
  else
    [ "$inexact" = "0" ] && exact=$((exact + 1))
    echo "ok   $file ($n rows, $([ "$inexact" = "0" ] && echo bit-exact || echo "within 1e-12"))"
  fi
done < "$data/runs.csv"

# Bad arguments and bad input: one line on stderr, exit 2.
expect_2() {
  local input="$1"; shift
  set +e
  printf '%b' "$input" | "$app" "$@" > /dev/null 2> "$tmp/err"
  local rc=$?
  set -e
  local lines
  lines=$(wc -l < "$tmp/err")
  if [ "$rc" != "2" ] || [ "$lines" != "1" ]; then
    echo "FAIL exit status $rc ($lines stderr lines) for: $*" >&2
    failed=$((failed + 1))
  fi
}
good='score\n1\n2\n'
expect_2 "$good" --method cpi --alpha 0.1 --lr 0.1 --bogus 1
expect_2 "$good" --method cpi --alpha 0.1 --lr
expect_2 "$good" --method cpi --alpha abc --lr 0.1
expect_2 "$good" --method cpi --alpha 1.5 --lr 0.1
expect_2 "$good" --method cpi --alpha 0 --lr 0.1
expect_2 "$good" --method nope --alpha 0.1 --lr 0.1
expect_2 "$good" --alpha 0.1 --lr 0.1
expect_2 "$good" --method aci --alpha 0.1 --lr 0.1 --aci-window 0
expect_2 "$good" --method cpi --alpha 0.1 --lr 0.1 --window 2.5
expect_2 'x,y\n1,2\n' --method cpi --alpha 0.1 --lr 0.1
expect_2 'a,score\n1,2\n3,oops\n' --method pcontrol --alpha 0.1 --lr 0.1
expect_2 '' --method aci --alpha 0.1 --lr 0.1

echo "$checked traces checked, $exact bit-exact, $failed failure(s)"
[ "$failed" = "0" ]
