# slidelink serve's frame costs (issue 15), included by bench/CMakeLists.txt with render:
# build/bench/serve_bench [CASE.json] [--frames N] [--size WxH] (docs/serve.md).
find_package(PkgConfig REQUIRED)
pkg_check_modules(BENCH_TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
add_executable(serve_bench ${CMAKE_CURRENT_LIST_DIR}/serve_bench.cpp)
target_link_libraries(serve_bench PRIVATE slidelink_serve PkgConfig::BENCH_TURBOJPEG)
target_compile_definitions(serve_bench PRIVATE SLIDELINK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
