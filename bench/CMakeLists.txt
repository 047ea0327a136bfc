# Benchmarks are programs, not tests: build with the project, run by hand
# (see README "Benchmarks").
add_executable(bench_cases bench_cases.cpp)
target_link_libraries(bench_cases PRIVATE slidelink_core)
if(SLIDELINK_RENDER)
  include(render.cmake OPTIONAL)
endif()
add_executable(bench_scaling bench_scaling.cpp)
target_link_libraries(bench_scaling PRIVATE slidelink_core)
