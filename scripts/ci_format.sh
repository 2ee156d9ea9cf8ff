#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Format check: every project .hpp/.cpp is already formatted by clang-format-14 with the repo's
# .clang-format (Google base, 100 columns). Fails listing the files and lines to fix.
# Files: those tracked by git (what CI sees); COCONAV_FORMAT_UNTRACKED=1 adds untracked,
# not-ignored files (useful before a commit). Generated files under build*/ are never checked.
# Fix: clang-format-14 -i <file>
# Usage: scripts/ci_format.sh
set -euo pipefail
cd "$(dirname "$0")/.."
fmt="${CLANG_FORMAT:-clang-format-14}"
command -v "$fmt" >/dev/null || { echo "$fmt not found (apt-get install clang-format-14)" >&2; exit 1; }
args=(--cached)
[ "${COCONAV_FORMAT_UNTRACKED:-0}" = 1 ] && args+=(--others --exclude-standard)
mapfile -t files < <(git ls-files "${args[@]}" -- '*.hpp' '*.cpp' | while read -r f; do
  [ -f "$f" ] && echo "$f"; done | LC_ALL=C sort -u)
[ ${#files[@]} -gt 0 ] || { echo "no files to check" >&2; exit 1; }
log="$(mktemp /tmp/coconav-format.XXXXXX)"
trap 'rm -f "$log"' EXIT
if ! "$fmt" --dry-run --Werror "${files[@]}" 2>"$log"; then
  mapfile -t bad < <(grep -E '^[^ ].*: (error|warning):' "$log" | cut -d: -f1 | sort -u)
  echo "format: ${#bad[@]} of ${#files[@]} files need '$fmt -i':" >&2
  for f in "${bad[@]}"; do
    echo "  $f (lines $(grep -E "^$f:[0-9]+:" "$log" | cut -d: -f2 | sort -un | tr '\n' ' ' |
      sed 's/ $//'))" >&2
  done
  exit 1
fi
echo "format: ${#files[@]} files OK"
