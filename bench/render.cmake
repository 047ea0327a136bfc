# Render benchmark (included by bench/CMakeLists.txt when SLIDELINK_RENDER).
# Run: build/bench/render_bench [CASE.json] [--frames N] [--no-matplotlib]
find_package(PkgConfig REQUIRED)
pkg_check_modules(BENCH_SWSCALE REQUIRED IMPORTED_TARGET libswscale libavutil)  # the conversion it compares against
pkg_check_modules(BENCH_X264 REQUIRED IMPORTED_TARGET x264)  # --x264-sweep: libx264 alone
add_executable(render_bench ${CMAKE_CURRENT_LIST_DIR}/render_bench.cpp)
target_link_libraries(render_bench PRIVATE slidelink_render slidelink_core PkgConfig::BENCH_SWSCALE PkgConfig::BENCH_X264)
target_compile_definitions(render_bench PRIVATE SLIDELINK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SLIDELINK_CLI="$<TARGET_FILE:slidelink>")
