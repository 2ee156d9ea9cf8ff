# SPDX-License-Identifier: MIT
# A downstream project that vendors CoCoNav with add_subdirectory. Checks that CoCoNav's tests,
# examples, benchmarks, -Werror and install rules are off when it is not the top-level project
# (unless the consumer asks for them), that every option it adds is prefixed COCONAV_, and that a
# consumer builds against the alias targets.
# Usage: cmake -S tests/consumer_subdir -B <dir> [-DCOCONAV_SOURCE_DIR=<repo>]
cmake_minimum_required(VERSION 3.16)
project(CoCoNavSubdirConsumer LANGUAGES CXX)

get_filename_component(_repo "${CMAKE_CURRENT_LIST_DIR}/../.." ABSOLUTE)
set(COCONAV_SOURCE_DIR "${_repo}" CACHE PATH "CoCoNav source tree to add_subdirectory")
option(CONSUMER_WITH_MPC "Also use CoCoNav::mpc" ON)
if(NOT DEFINED CMAKE_CXX_STANDARD)
  set(CMAKE_CXX_STANDARD 17)
endif()
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

# COCONAV_INSTALL defaults to OFF here; a consumer that re-exports CoCoNav passes
# -DCOCONAV_INSTALL=ON (scripts/ci_install_test.sh checks that path too).
set(_install_requested OFF)
if(DEFINED COCONAV_INSTALL AND COCONAV_INSTALL)
  set(_install_requested ON)
endif()
get_cmake_property(_cache_before CACHE_VARIABLES)
add_subdirectory(${COCONAV_SOURCE_DIR} coconav)
get_cmake_property(_cache_after CACHE_VARIABLES)
# project(CoCoNav VERSION ...) sets CoCoNav_VERSION in CoCoNav's directory scope only.
get_directory_property(CoCoNav_VERSION DIRECTORY ${COCONAV_SOURCE_DIR} DEFINITION CoCoNav_VERSION)

# Defaults when not top level.
foreach(opt COCONAV_BUILD_TESTS COCONAV_BUILD_EXAMPLES COCONAV_BUILD_BENCHMARKS
            COCONAV_BUILD_FUZZERS COCONAV_WERROR COCONAV_SANITIZE)
  if(NOT DEFINED ${opt})
    message(FATAL_ERROR "CoCoNav no longer defines the option ${opt} (update docs/packaging.md)")
  endif()
  if(${opt})
    message(FATAL_ERROR "${opt} must default to OFF when CoCoNav is not the top-level project")
  endif()
endforeach()
if(NOT DEFINED COCONAV_INSTALL)
  message(FATAL_ERROR
    "CoCoNav no longer defines the option COCONAV_INSTALL (update docs/packaging.md)")
endif()
if(COCONAV_INSTALL AND NOT _install_requested)
  message(FATAL_ERROR
    "COCONAV_INSTALL must default to OFF when CoCoNav is not the top-level project")
endif()
if(TARGET coconav_core_tests OR TARGET coconav_mpc_tests OR TARGET coconav_bench)
  message(FATAL_ERROR "CoCoNav created test or benchmark targets inside a consumer build")
endif()

# Every option (BOOL cache entry) CoCoNav adds carries the COCONAV_ prefix. Cache entries made by
# find_package of the dependencies (<Pkg>_DIR, GNUInstallDirs' CMAKE_INSTALL_*) are not options.
foreach(var IN LISTS _cache_after)
  if(var IN_LIST _cache_before)
    continue()
  endif()
  get_property(type CACHE ${var} PROPERTY TYPE)
  if(type STREQUAL "BOOL" AND NOT var MATCHES "^COCONAV_")
    message(FATAL_ERROR "add_subdirectory(CoCoNav) added the unprefixed option ${var}")
  endif()
endforeach()

include(${COCONAV_SOURCE_DIR}/tests/consumer/consumer_checks.cmake)
coconav_consumer_check_targets(${CONSUMER_WITH_MPC})

add_executable(coconav_subdir_consumer ${COCONAV_SOURCE_DIR}/tests/consumer/main.cpp)
target_link_libraries(coconav_subdir_consumer PRIVATE CoCoNav::core)
target_compile_definitions(coconav_subdir_consumer PRIVATE
  CONSUMER_EXPECTED_VERSION="${CoCoNav_VERSION}")
if(CONSUMER_WITH_MPC)
  target_sources(coconav_subdir_consumer PRIVATE ${COCONAV_SOURCE_DIR}/tests/consumer/uses_mpc.cpp)
  target_link_libraries(coconav_subdir_consumer PRIVATE CoCoNav::mpc)
  target_compile_definitions(coconav_subdir_consumer PRIVATE CONSUMER_WITH_MPC=1)
endif()
coconav_consumer_strict_warnings(coconav_subdir_consumer)

enable_testing()
add_test(NAME coconav_subdir_consumer COMMAND coconav_subdir_consumer)
