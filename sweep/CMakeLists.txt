# sweep: parameter studies (issue 17, docs/sweep.md). The sweep file's
# expansion and validation, the run's result files and the summary; the
# commands are in app/cmd_sweep.cpp. Core only.
add_library(slidelink_sweep STATIC spec.cpp result.cpp)
target_include_directories(slidelink_sweep PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(slidelink_sweep PUBLIC slidelink_core)
set_target_properties(slidelink_sweep PROPERTIES POSITION_INDEPENDENT_CODE ON)  # the render module links it too (plot-sweep)
