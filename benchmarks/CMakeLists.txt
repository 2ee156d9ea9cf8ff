# SPDX-License-Identifier: MIT
find_package(benchmark REQUIRED)
file(GLOB COCONAV_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(COCONAV_BENCH_SOURCES)
  add_executable(coconav_bench ${COCONAV_BENCH_SOURCES})
  coconav_configure_own_target(coconav_bench)
  target_link_libraries(coconav_bench PRIVATE CoCoNav::coconav benchmark::benchmark)
endif()
