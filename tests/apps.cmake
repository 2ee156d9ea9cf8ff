# SPDX-License-Identifier: MIT
# Tests that run the built command-line apps. Include from tests/CMakeLists.txt:
#   include(${CMAKE_CURRENT_SOURCE_DIR}/apps.cmake)
# The app target is defined later (examples/), which is fine: $<TARGET_FILE:...> is resolved at
# generation time.
if(COCONAV_BUILD_EXAMPLES)
  find_program(COCONAV_BASH bash)
  if(COCONAV_BASH)
    add_test(NAME CalibrateApp.ReproducesReferenceTraces
             COMMAND ${COCONAV_BASH} ${CMAKE_CURRENT_LIST_DIR}/../scripts/check_calibrate_app.sh
                     $<TARGET_FILE:coconav_calibrate> ${CMAKE_CURRENT_LIST_DIR}/data/cpi)
    set_tests_properties(CalibrateApp.ReproducesReferenceTraces PROPERTIES TIMEOUT 120)
  endif()
endif()

# coconav_crowdnav --set KEY=VALUE: a bad override is a usage error (status 2, one stderr line);
# a valid one changes the outcome of a deterministic one-episode run.
if(COCONAV_BUILD_EXAMPLES AND COCONAV_BASH)
  add_test(NAME CrowdnavApp.BadOverrideIsUsageError
           COMMAND ${COCONAV_BASH} ${CMAKE_CURRENT_LIST_DIR}/../scripts/check_crowdnav_app.sh
                   $<TARGET_FILE:coconav_crowdnav> usage)
  add_test(NAME CrowdnavApp.OverrideChangesOutcome
           COMMAND ${COCONAV_BASH} ${CMAKE_CURRENT_LIST_DIR}/../scripts/check_crowdnav_app.sh
                   $<TARGET_FILE:coconav_crowdnav> override)
  set_tests_properties(CrowdnavApp.BadOverrideIsUsageError CrowdnavApp.OverrideChangesOutcome
                       PROPERTIES TIMEOUT 120)
endif()
