# SPDX-License-Identifier: MIT
# shellcheck shell=bash
# Sourced by scripts/lever_table.sh, frontier.sh, clearance.sh and guidance.sh: runs one
# coconav_crowdnav configuration per row, robot-blind and robot-aware, 12 pedestrians, the
# three flows, and writes OUT/lever<i>_<mode>.json and OUT/index.txt for scripts/make_lever_table.py.
# run_table_rows APP OUT SEED TRIALS THREADS ROW...
#   ROW: "name|method|--set overrides (space separated)|extra flags"
run_table_rows() {
  local app="$1" out="$2" seed="$3" trials="$4" threads="$5"
  shift 5
  mkdir -p "$out"
  rm -f "$out/index.tmp"
  local i=0 entry name method sets extra s mode
  for entry in "$@"; do
    IFS='|' read -r name method sets extra <<<"$entry"
    local args=()
    for s in $sets; do args+=(--set "$s"); done
    for mode in blind aware; do
      local flags=()
      [ "$mode" = aware ] && flags+=(--robot-aware)
      # shellcheck disable=SC2206
      [ -n "$extra" ] && flags+=($extra)
      "$app" --scenario all --peds 12 --trials "$trials" --seed "$seed" --method "$method" \
        --threads "$threads" --quiet "${args[@]}" "${flags[@]}" \
        --json "$out/lever${i}_${mode}.json" >/dev/null
    done
    echo "$i|$name" >>"$out/index.tmp"
    i=$((i + 1))
  done
  mv "$out/index.tmp" "$out/index.txt"
}
