#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Packaging test: installs CoCoNav into a temporary prefix and builds the downstream project
# tests/consumer against it with find_package (C++17 and C++20, with and without Ceres, and
# with COMPONENTS core / mpc: the core component must not look for Ceres nor print its
# dependencies' messages), then builds tests/consumer_subdir, which vendors the source tree with
# add_subdirectory. The consumer includes the umbrella headers coconav/core.hpp and coconav.hpp.
# Usage: scripts/ci_install_test.sh     (work dir: a fresh temporary directory, removed at exit;
#        COCONAV_INSTALL_TEST_DIR=<dir> keeps it)
set -euo pipefail
cd "$(dirname "$0")/.."
repo="$(pwd)"
jobs="${COCONAV_JOBS:-$(nproc)}"
if [ -n "${COCONAV_INSTALL_TEST_DIR:-}" ]; then
  work="$COCONAV_INSTALL_TEST_DIR"
  rm -rf "$work"
  mkdir -p "$work"
else
  work="$(mktemp -d /tmp/coconav-install-test.XXXXXX)"
  trap 'rm -rf "$work"' EXIT
fi

# install_variant <name> <extra cmake args...>: configures the library alone and installs it.
install_variant() {
  local name="$1"
  shift
  echo "== install ($name) into $work/prefix-$name"
  cmake -S "$repo" -B "$work/build-$name" -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_INSTALL_PREFIX="$work/prefix-$name" -DCOCONAV_BUILD_TESTS=OFF \
    -DCOCONAV_BUILD_EXAMPLES=OFF -DCOCONAV_BUILD_BENCHMARKS=OFF "$@" >"$work/$name.configure.log" ||
    { cat "$work/$name.configure.log"; return 1; }
  cmake --install "$work/build-$name" >"$work/$name.install.log" ||
    { cat "$work/$name.install.log"; return 1; }
  local prefix="$work/prefix-$name"
  # Every public header is installed, and the package files are where find_package looks.
  local n_src n_inst
  n_src="$(cd include && find coconav -name '*.hpp' | sort | tee "$work/src-headers.txt" | wc -l)"
  n_inst="$(cd "$prefix/include" && find coconav -name '*.hpp' | sort | tee "$work/inst-headers.txt" | wc -l)"
  if ! diff -u "$work/src-headers.txt" "$work/inst-headers.txt"; then
    echo "installed headers differ from include/" >&2
    return 1
  fi
  for f in CoCoNavConfig.cmake CoCoNavConfigVersion.cmake CoCoNavCoreTargets.cmake; do
    ls "$prefix"/lib*/cmake/CoCoNav/"$f" >/dev/null ||
      { echo "missing $f under $prefix/lib*/cmake/CoCoNav" >&2; return 1; }
  done
  echo "   $n_inst headers (of $n_src) and the CMake package files installed"
}

# consume <prefix-name> <std> <with_mpc> [components]: builds and runs tests/consumer against a
# prefix, with find_package(CoCoNav COMPONENTS <components>) when given.
consume() {
  local name="$1" std="$2" mpc="$3" comps="${4:-}" type="${5-Release}"
  local dir="$work/consumer-$1-cxx$2${4:+-$4}${type:-NoBuildType}"
  echo "== find_package consumer: prefix $name, C++$std, CoCoNav::mpc $mpc${comps:+, COMPONENTS $comps}, build type '${type}'"
  cmake -S tests/consumer -B "$dir" -DCMAKE_BUILD_TYPE="$type" \
    -DCMAKE_PREFIX_PATH="$work/prefix-$name" -DCMAKE_CXX_STANDARD="$std" \
    -DCONSUMER_WITH_MPC="$mpc" -DCONSUMER_COMPONENTS="$comps" >"$dir.configure.log" 2>&1 ||
    { cat "$dir.configure.log"; return 1; }
  grep -- "-- CoCoNav " "$dir.configure.log" | sed 's/^/   /'
  if [ "$comps" = core ] && grep -iE 'ceres|suitesparse|metis|glog|gflags' "$dir.configure.log"; then
    echo "find_package(CoCoNav COMPONENTS core) printed the Ceres lines above" >&2
    return 1
  fi
  cmake --build "$dir" -j "$jobs" >"$dir.build.log" || { cat "$dir.build.log"; return 1; }
  "$dir/coconav_consumer" | sed 's/^/   /'
}

install_variant full
ls "$work"/prefix-full/lib*/cmake/CoCoNav/CoCoNavMpcTargets.cmake >/dev/null ||
  { echo "the full package has no CoCoNavMpcTargets.cmake" >&2; exit 1; }
# Each consumer of CoCoNav::mpc links the static Ceres (about a minute on two cores); the C++20
# consumers use the core only (the C++20 build of the Ceres code is scripts/ci_all.sh test20).
consume full 17 ON
consume full 20 OFF
consume full 17 OFF core
consume full 17 ON mpc
# CMake's default: no build type, no optimisation. The defaults must still move the robot.
consume full 17 ON "" ""
# The docs' snippets as a downstream project (the README's find_package lines are from its
# CMakeLists.txt): COMPONENTS core, then mpc, against the full package.
dir="$work/snippets"
echo "== docs snippets (examples/snippets) against the installed package"
cmake -S examples/snippets -B "$dir" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$work/prefix-full" >"$dir.configure.log" 2>&1 ||
  { cat "$dir.configure.log"; exit 1; }
cmake --build "$dir" -j "$jobs" >"$dir.build.log" 2>&1 || { cat "$dir.build.log"; exit 1; }
ctest --test-dir "$dir" --output-on-failure | grep -E "tests passed|Failed|\*\*\*" | sed 's/^/   /'
ctest --test-dir "$dir" >/dev/null || { echo "a docs snippet failed" >&2; exit 1; }
install_variant core -DCOCONAV_WITH_CERES=OFF
# The core-only package must not ask for Ceres and must not provide CoCoNav::mpc.
if grep -qs "CoCoNav::mpc\|Ceres" "$work"/prefix-core/lib*/cmake/CoCoNav/*Targets*.cmake; then
  echo "the package built with COCONAV_WITH_CERES=OFF exports CoCoNav::mpc or needs Ceres" >&2
  exit 1
fi
consume core 17 OFF
consume core 17 OFF core
# Asking a Ceres-less package for the mpc component must fail at configure time.
if cmake -S tests/consumer -B "$work/consumer-core-mpc" -DCMAKE_PREFIX_PATH="$work/prefix-core" \
  -DCONSUMER_COMPONENTS=mpc >"$work/consumer-core-mpc.log" 2>&1; then
  echo "find_package(CoCoNav COMPONENTS mpc) succeeded on a package without Ceres" >&2
  exit 1
fi
echo "   COMPONENTS mpc on the Ceres-less package: refused, as it must be"

for std in 17 20; do
  dir="$work/subdir-cxx$std"
  mpc=ON
  [ "$std" = 17 ] || mpc=OFF # as above: the C++20 consumer uses the core only
  echo "== add_subdirectory consumer: C++$std, CoCoNav::mpc $mpc"
  cmake -S tests/consumer_subdir -B "$dir" -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_CXX_STANDARD="$std" -DCOCONAV_SOURCE_DIR="$repo" -DCONSUMER_WITH_MPC="$mpc" \
    >"$dir.configure.log" ||
    { cat "$dir.configure.log"; exit 1; }
  cmake --build "$dir" -j "$jobs" >"$dir.build.log" || { cat "$dir.build.log"; exit 1; }
  "$dir/coconav_subdir_consumer" | sed 's/^/   /'
done
# A vendoring project that re-exports CoCoNav opts in to its install rules.
dir="$work/subdir-install"
echo "== add_subdirectory consumer with -DCOCONAV_INSTALL=ON"
cmake -S tests/consumer_subdir -B "$dir" -DCMAKE_BUILD_TYPE=Release -DCOCONAV_SOURCE_DIR="$repo" \
  -DCOCONAV_INSTALL=ON -DCMAKE_INSTALL_PREFIX="$work/prefix-subdir" >"$dir.configure.log" ||
  { cat "$dir.configure.log"; exit 1; }
cmake --install "$dir" >"$dir.install.log" || { cat "$dir.install.log"; exit 1; }
ls "$work"/prefix-subdir/lib*/cmake/CoCoNav/CoCoNavConfig.cmake >/dev/null ||
  { echo "COCONAV_INSTALL=ON under add_subdirectory installed no CMake package" >&2; exit 1; }
echo "   CMake package installed from the vendored tree"
echo "install test: OK"
