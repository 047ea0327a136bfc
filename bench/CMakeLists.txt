# Benchmarks are programs, not tests: build with the project, run by hand
# (see docs/performance.md).
add_executable(bench_cases bench_cases.cpp)
target_link_libraries(bench_cases PRIVATE slidelink_core)
if(SLIDELINK_RENDER)
  include(render.cmake OPTIONAL)
endif()
add_executable(bench_scaling bench_scaling.cpp)
target_link_libraries(bench_scaling PRIVATE slidelink_core)
# Work-precision (issue 4): build/bench/work_precision [CASES...] [--variant L="k=v"] (docs/performance.md, "Work-precision").
add_executable(work_precision work_precision.cpp)
target_link_libraries(work_precision PRIVATE slidelink_core $<TARGET_NAME_IF_EXISTS:slidelink_sundials>)
if(TARGET slidelink_sundials)
  target_compile_definitions(work_precision PRIVATE SLIDELINK_HAVE_SUNDIALS)
endif()
if(SLIDELINK_RENDER)
  target_link_libraries(work_precision PRIVATE slidelink_render slidelink_core)
  target_compile_definitions(work_precision PRIVATE SLIDELINK_HAVE_RENDER)
endif()
