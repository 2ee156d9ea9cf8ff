# SPDX-License-Identifier: MIT
# Allocation checks. Each is its own executable because it replaces the global operator new,
# which would otherwise count every allocation of the other tests in the same program.
if(COCONAV_WITH_CERES)
  add_executable(coconav_mpc_alloc_test mpc_alloc_test.cpp)
  coconav_configure_own_target(coconav_mpc_alloc_test)
  target_include_directories(coconav_mpc_alloc_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
  target_link_libraries(coconav_mpc_alloc_test PRIVATE CoCoNav::coconav)
  add_test(NAME coconav_mpc_alloc_test COMMAND coconav_mpc_alloc_test)
endif()
if(COCONAV_WITH_CERES)
  add_executable(coconav_planner_alloc_test planner_alloc_test.cpp)
  coconav_configure_own_target(coconav_planner_alloc_test)
  target_link_libraries(coconav_planner_alloc_test PRIVATE CoCoNav::coconav)
  add_test(NAME coconav_planner_alloc_test COMMAND coconav_planner_alloc_test)
endif()
