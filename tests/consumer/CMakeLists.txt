# SPDX-License-Identifier: MIT
# A downstream project that consumes an installed CoCoNav through find_package.
# Built by scripts/ci_install_test.sh against a temporary install prefix; it is not part of the
# main build. Usage:
#   cmake -S tests/consumer -B <dir> -DCMAKE_PREFIX_PATH=<prefix> [-DCMAKE_CXX_STANDARD=20]
#         [-DCONSUMER_WITH_MPC=OFF]
cmake_minimum_required(VERSION 3.16)
project(CoCoNavConsumer LANGUAGES CXX)

option(CONSUMER_WITH_MPC "Also use CoCoNav::mpc (the installed package must provide it)" ON)
if(NOT DEFINED CMAKE_CXX_STANDARD)
  set(CMAKE_CXX_STANDARD 17)
endif()
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

find_package(CoCoNav CONFIG REQUIRED)
message(STATUS "CoCoNav ${CoCoNav_VERSION} from ${CoCoNav_DIR}")

include(${CMAKE_CURRENT_LIST_DIR}/consumer_checks.cmake)
coconav_consumer_check_targets(${CONSUMER_WITH_MPC})

add_executable(coconav_consumer main.cpp)
target_link_libraries(coconav_consumer PRIVATE CoCoNav::core)
target_compile_definitions(coconav_consumer PRIVATE
  CONSUMER_EXPECTED_VERSION="${CoCoNav_VERSION}")
if(CONSUMER_WITH_MPC)
  target_sources(coconav_consumer PRIVATE uses_mpc.cpp)
  target_link_libraries(coconav_consumer PRIVATE CoCoNav::mpc)
  target_compile_definitions(coconav_consumer PRIVATE CONSUMER_WITH_MPC=1)
endif()
coconav_consumer_strict_warnings(coconav_consumer)

enable_testing()
add_test(NAME coconav_consumer COMMAND coconav_consumer)
