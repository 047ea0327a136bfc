# slidelink serve (issue 15) without a browser: its parts, and the server as
# a process (token, 400/413, idle frames and CPU, 100 connections, a
# recording against `slidelink run`, SIGTERM mid-recording).
find_package(PkgConfig REQUIRED)
find_package(ZLIB REQUIRED)
pkg_check_modules(TEST_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
pkg_check_modules(TEST_TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
pkg_check_modules(TEST_IMGUI REQUIRED IMPORTED_TARGET imgui)
add_executable(test_serve main.cpp test_serve_units.cpp test_serve_partial.cpp test_serve_process.cpp)
set_source_files_properties(test_serve_process.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)  # httplib.h's <resolv.h>
target_link_libraries(test_serve PRIVATE slidelink_serve doctest::doctest
  PkgConfig::TEST_HTTPLIB PkgConfig::TEST_TURBOJPEG PkgConfig::TEST_IMGUI ZLIB::ZLIB)
target_include_directories(test_serve PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_serve PRIVATE SLIDELINK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SLIDELINK_BINARY="$<TARGET_FILE:slidelink>")
add_dependencies(test_serve slidelink slidelink_draw)
# One ctest entry per case: the process cases each start a server, ctest -j spreads them.
# One variable only: a ';' in ENVIRONMENT splits doctest_discover_tests' PROPERTIES.
# The server processes end with OSMesa's never-freed globals (tests/render/lsan.supp).
doctest_discover_tests(test_serve PROPERTIES TIMEOUT 120
  ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/render/lsan.supp:print_suppressions=0")
