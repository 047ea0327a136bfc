# Headless render tests (OSMesa, libpng, libav*), small images.
find_package(PkgConfig REQUIRED)
pkg_check_modules(TEST_LIBAV REQUIRED IMPORTED_TARGET libavcodec libavformat libavutil)
pkg_check_modules(TEST_IMGUI REQUIRED IMPORTED_TARGET imgui)  # a scene annotation drawn over the panel (test_scene)
add_executable(test_render main.cpp helpers.cpp test_scene.cpp test_writers.cpp test_plot.cpp)
target_link_libraries(test_render PRIVATE slidelink_render slidelink_core doctest::doctest PkgConfig::TEST_LIBAV PkgConfig::TEST_IMGUI)
# `slidelink figures` end to end (issue 16): runs the executable.
target_sources(test_render PRIVATE test_figures.cpp)
target_compile_definitions(test_render PRIVATE SLIDELINK_BINARY="$<TARGET_FILE:slidelink>"
  SLIDELINK_SOURCE_DIR="${PROJECT_SOURCE_DIR}" $<$<BOOL:${SLIDELINK_SANITIZE}>:SLIDELINK_SANITIZE_BUILD>)
add_dependencies(test_render slidelink)
# One ctest entry per suite so ctest -j spreads them.
foreach(suite scene overlay writers mp4 plot figures)
  add_test(NAME render.${suite} COMMAND test_render --test-suite=${suite})
  set_tests_properties(render.${suite} PROPERTIES TIMEOUT 120
    ENVIRONMENT "TMPDIR=${CMAKE_CURRENT_BINARY_DIR};LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0")
endforeach()
