#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# API reference: runs doxygen with the repository's Doxyfile on include/ and fails when doxygen
# reports any warning (documentation errors such as unknown commands, @param names that do not
# exist, unbalanced groups). Undocumented members are not warnings (see Doxyfile).
# Output: build/docs/html/index.html (COCONAV_DOCS_DIR=<dir> elsewhere); warnings in
# <dir>/warnings.log.
# Usage: scripts/ci_doxygen.sh
set -euo pipefail
cd "$(dirname "$0")/.."
command -v doxygen >/dev/null || { echo "doxygen not found (apt-get install doxygen)" >&2; exit 1; }
out="${COCONAV_DOCS_DIR:-build/docs}"
mkdir -p "$out"
log="$out/warnings.log"
rm -f "$log"
COCONAV_VERSION="$(sed -nE 's/^#define COCONAV_VERSION_STRING "([^"]+)"/\1/p' include/coconav/version.hpp)"
export COCONAV_VERSION
rc=0
{ cat Doxyfile; echo "OUTPUT_DIRECTORY = $out"; echo "WARN_LOGFILE = $log"; } | doxygen - || rc=$?
if [ "$rc" -ne 0 ] || [ -s "$log" ]; then
  # doxygen repeats a warning once per output pass; show each once.
  n="$(grep -E ': (warning|error): ' "$log" 2>/dev/null | sort -u | wc -l)"
  echo "doxygen: $n distinct warnings (exit $rc):" >&2
  awk '!seen[$0]++' "$log" >&2
  exit 1
fi
echo "doxygen: OK, no warnings ($out/html/index.html, version $COCONAV_VERSION)"
