#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Installs the Debian 12 packages CoCoNav needs, only those that are missing.
# Usage: scripts/install_deps.sh [extra-package ...]
set -euo pipefail
pkgs=(cmake g++ make libeigen3-dev libceres-dev libgtest-dev libgmock-dev libbenchmark-dev "$@")
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing: ${missing[*]}" >&2
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq || true
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
