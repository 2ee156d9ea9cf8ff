# SPDX-License-Identifier: MIT
# Each examples/*.cpp is one executable named after its file.
file(GLOB COCONAV_EXAMPLE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src IN LISTS COCONAV_EXAMPLE_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  coconav_configure_own_target(${name})
  target_link_libraries(${name} PRIVATE CoCoNav::coconav)
  target_compile_definitions(${name} PRIVATE
    COCONAV_ETH_UCY_DEFAULT_DIR="${PROJECT_SOURCE_DIR}/../shared/data/eth_ucy")
endforeach()
