#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Checks of the coconav_crowdnav app's --set KEY=VALUE option (run by ctest, tests/apps.cmake).
#   usage:    a bad --set (unknown key, non-numeric or non-finite value, missing '=', a value the
#             configuration rejects) exits with status 2 and one line on stderr; --help lists
#             the keys.
#   override: a one-episode run is deterministic without --set, and --set certifier.d_safe_m=5
#             changes its outcome: a different CSV row and a higher ledger violation rate
#             (V_k = 1{h_k < d_safe}), and the JSON config records the override.
# Usage: scripts/check_crowdnav_app.sh path/to/coconav_crowdnav usage|override
set -euo pipefail
app="${1:?path to coconav_crowdnav}"
mode="${2:?usage or override}"
[ -x "$app" ] || { echo "not executable: $app" >&2; exit 1; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
fail=0

expect_usage_error() { # description args...
  local what="$1"; shift
  local rc=0
  "$app" --quiet --trials 1 --peds 4 --scenario opposing --method coconav "$@" \
    > "$tmp/out" 2> "$tmp/err" || rc=$?
  local lines
  lines=$(wc -l < "$tmp/err")
  if [ "$rc" != 2 ] || [ "$lines" != 1 ] || [ -s "$tmp/out" ]; then
    echo "FAIL $what: exit $rc (want 2), $lines stderr lines (want 1), stdout $(wc -c < "$tmp/out") bytes (want 0)"
    cat "$tmp/err"
    fail=1
  else
    echo "ok   $what: $(cat "$tmp/err")"
  fi
}

case "$mode" in
  usage)
    expect_usage_error "unknown key" --set no.such.key=1
    expect_usage_error "non-numeric value" --set certifier.d_safe_m=abc
    expect_usage_error "empty value" --set certifier.epsilon_m=
    expect_usage_error "missing =" --set certifier.d_safe_m
    expect_usage_error "non-finite value" --set mpc.weights.pedestrian=inf
    expect_usage_error "non-integral integer" --set mpc.max_iterations=2.5
    expect_usage_error "rejected value" --set certifier.d_safe_m=-0.1
    expect_usage_error "rejected delay exponent" --set delay_learning_rate_exponent=-1
    expect_usage_error "second --set bad" --set certifier.d_safe_m=0.2 --set mpc.weight.pedestrian=1
    # Other bad options print the usage after their one-line message: exit 2, message first.
    # expect_option_error OPTION VALUE...: each bad VALUE exits 2, names OPTION first, no stdout.
    expect_option_error() {
      local opt="$1" v rc
      shift
      for v in "$@"; do
        rc=0
        "$app" --quiet --trials 1 --peds 4 --scenario opposing --method coconav \
          "$opt" "$v" > "$tmp/out" 2> "$tmp/err" || rc=$?
        if [ "$rc" = 2 ] && head -n 1 "$tmp/err" | grep -q -- "$opt" && [ ! -s "$tmp/out" ]; then
          echo "ok   $opt $v: $(head -n 1 "$tmp/err")"
        else
          echo "FAIL $opt $v: exit $rc (want 2)"; head -n 1 "$tmp/err"; fail=1
        fi
      done
    }
    expect_option_error --exit-clearance -1 far
    expect_option_error --spawn-clearance 0 -2 near
    expect_option_error --crowd orcas SocialForce ""
    # The whole text first: grep -q on a pipe may exit before the app has written it all, and
    # the app's SIGPIPE then fails the pipeline (pipefail).
    "$app" --help > "$tmp/help"
    if grep -q "certifier.d_safe_m" "$tmp/help"; then
      echo "ok   --help lists the keys"
    else
      echo "FAIL --help does not list certifier.d_safe_m"; fail=1
    fi
    ;;
  override)
    common=(--quiet --method coconav --scenario opposing --peds 4 --trials 1 --seed 1
            --time-limit 30)
    "$app" "${common[@]}" --csv "$tmp/a.csv" > /dev/null
    "$app" "${common[@]}" --csv "$tmp/b.csv" > /dev/null
    "$app" "${common[@]}" --set certifier.d_safe_m=5 --csv "$tmp/c.csv" \
      --json "$tmp/c.json" > /dev/null
    # Drop the wall-clock columns (cycle_ms_*), keep every simulated quantity.
    strip() { awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i !~ /^cycle_ms/) k[i] = 1 }
                      { s = ""; for (i = 1; i <= NF; i++) if (k[i]) s = s $i ","; print s }' "$1"; }
    col() { awk -F, -v name="$2" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == name) c = i }
                                  NR == 2 { print $c }' "$1"; }
    if [ "$(strip "$tmp/a.csv")" != "$(strip "$tmp/b.csv")" ]; then
      echo "FAIL the run without --set is not deterministic"; fail=1
    else
      echo "ok   default run is deterministic"
    fi
    if [ "$(strip "$tmp/a.csv")" = "$(strip "$tmp/c.csv")" ]; then
      echo "FAIL --set certifier.d_safe_m=5 did not change the outcome"; fail=1
    else
      echo "ok   --set certifier.d_safe_m=5 changes the outcome"
    fi
    va="$(col "$tmp/a.csv" violation_rate)"
    vc="$(col "$tmp/c.csv" violation_rate)"
    if awk -v a="$va" -v c="$vc" 'BEGIN { exit !(c > a) }'; then
      echo "ok   violation rate $va -> $vc with d_safe 5 m"
    else
      echo "FAIL violation rate $va -> $vc: d_safe 5 m should raise it"; fail=1
    fi
    if grep -qE '"overrides":\[\{"key":"certifier.d_safe_m","value":5(\.0)?\}\]' "$tmp/c.json"; then
      echo "ok   JSON config records the override"
    else
      echo "FAIL JSON config lacks the override"; fail=1
    fi
    # --crowd orca changes the crowd (and so the outcome) and is recorded in the config.
    "$app" "${common[@]}" --crowd orca --csv "$tmp/o.csv" --json "$tmp/o.json" > /dev/null
    if [ "$(strip "$tmp/a.csv")" = "$(strip "$tmp/o.csv")" ]; then
      echo "FAIL --crowd orca did not change the outcome"; fail=1
    else
      echo "ok   --crowd orca changes the outcome"
    fi
    if grep -q '"crowd":"orca"' "$tmp/o.json" && grep -q '"crowd":"social-force"' "$tmp/c.json"; then
      echo "ok   JSON config records the crowd model"
    else
      echo "FAIL JSON config lacks the crowd model"; fail=1
    fi
    ;;
  *) echo "unknown mode $mode" >&2; exit 1 ;;
esac
exit $fail
