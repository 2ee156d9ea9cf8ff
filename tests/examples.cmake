# SPDX-License-Identifier: MIT
# The numbered tutorial examples as tests: each exits 0 only when its own check holds. Include
# from tests/CMakeLists.txt:
#   include(${CMAKE_CURRENT_SOURCE_DIR}/examples.cmake)
# The example targets are defined later (examples/), which is fine: $<TARGET_FILE:...> is
# resolved at generation time. Only examples whose source exists are registered.
if(COCONAV_BUILD_EXAMPLES)
  set(COCONAV_NUMBERED_EXAMPLES
      01_calibrate_offline
      02_custom_dynamics_and_predictor
      03_certify_and_fall_back
      04_full_loop_figures)
  foreach(ex IN LISTS COCONAV_NUMBERED_EXAMPLES)
    if(NOT EXISTS ${CMAKE_CURRENT_LIST_DIR}/../examples/${ex}.cpp)
      continue()
    endif()
    if(ex STREQUAL "04_full_loop_figures")
      add_test(NAME Examples.${ex}
               COMMAND $<TARGET_FILE:${ex}> ${CMAKE_CURRENT_BINARY_DIR}/figures_04)
    else()
      add_test(NAME Examples.${ex} COMMAND $<TARGET_FILE:${ex}>)
    endif()
    set_tests_properties(Examples.${ex} PROPERTIES TIMEOUT 600)
  endforeach()
endif()
