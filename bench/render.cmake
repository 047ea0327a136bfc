# Render benchmark (included by bench/CMakeLists.txt when SLIDELINK_RENDER).
# Run: build/bench/render_bench [CASE.json] [--frames N] [--no-matplotlib]
add_executable(render_bench ${CMAKE_CURRENT_LIST_DIR}/render_bench.cpp)
target_link_libraries(render_bench PRIVATE slidelink_render slidelink_core)
target_compile_definitions(render_bench PRIVATE SLIDELINK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
