# One thin executable per job: apps/fungraph-<job>.cpp -> fungraph-<job>.
file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fungraph-*.cpp)
foreach(src ${app_sources})
  get_filename_component(app ${src} NAME_WE)
  add_executable(${app} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/app_common.cpp)
  target_link_libraries(${app} PRIVATE fungraph::bench CLI11::CLI11 fungraph_warnings)
  set_target_properties(${app} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endforeach()
# fungraph-bench sweep draws its plot with scripts/plot_sweep.py from the source tree.
target_compile_definitions(fungraph-bench PRIVATE FUNGRAPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
