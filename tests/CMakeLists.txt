find_package(doctest REQUIRED)
include(${doctest_DIR}/doctest.cmake)

add_executable(core_tests
  support.cpp test_element.cpp test_kinematics.cpp test_modal_static.cpp test_energy.cpp test_dynamics.cpp test_load.cpp test_stress.cpp alloc_counter.cpp test_convergence.cpp test_modal_reference.cpp test_radau.cpp test_spectral.cpp test_input_sweep.cpp test_assembly_reference.cpp
  test_joint_forces.cpp test_joint_forces_runs.cpp test_csv_columns.cpp test_gravity.cpp test_coupled.cpp test_spectral_forces.cpp)
# The progress line's text (issue 16): app/progress.cpp has no dependency, so it rides along here.
target_sources(core_tests PRIVATE test_progress.cpp ${PROJECT_SOURCE_DIR}/app/progress.cpp)
# Sweep files' expansion and validation, the summary's figures (issue 17): sweep/ is core plus JSON.
target_sources(core_tests PRIVATE test_sweep.cpp)
target_link_libraries(core_tests PRIVATE slidelink_sweep slidelink_core doctest::doctest)
target_include_directories(core_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(core_tests PRIVATE SLIDELINK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
doctest_discover_tests(core_tests)
if(TARGET slidelink_sundials)  # CVODE baselines (sundials/)
  add_executable(sundials_tests support.cpp test_sundials.cpp)
  target_link_libraries(sundials_tests PRIVATE slidelink_sundials doctest::doctest)
  target_include_directories(sundials_tests PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(sundials_tests PRIVATE SLIDELINK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  doctest_discover_tests(sundials_tests)
endif()

add_test(NAME cli_contract
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_contract.sh $<TARGET_FILE:slidelink> ${PROJECT_SOURCE_DIR}/cases)
# plot opens the render stack, whose libraries leak at exit under LeakSanitizer.
set_tests_properties(cli_contract PROPERTIES
  ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/render/lsan.supp:print_suppressions=0")

if(SLIDELINK_RENDER AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render/CMakeLists.txt)
  add_subdirectory(render)
  add_subdirectory(serve)    # slidelink serve without a browser (issue 15)
  add_subdirectory(browser)  # and in headless Chromium
endif()

add_subdirectory(sweep)  # sweep, GNU parallel, Slurm (issue 17)

# ctest splits test names at ';' and the halves then match no doctest case
# (they pass while running nothing): keep ';' out of test case names.
add_test(NAME doctest_names_have_no_semicolon
         COMMAND sh -c "! $<TARGET_FILE:core_tests> --list-test-cases | grep -q ';'")

# The progress line on a pseudo-terminal, and not on a pipe (issue 16).
if(SLIDELINK_RENDER AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render/CMakeLists.txt)
  add_executable(pty_run pty_run.cpp)
  target_link_libraries(pty_run PRIVATE util)
  add_test(NAME progress_tty
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/progress_tty.sh $<TARGET_FILE:slidelink> $<TARGET_FILE:pty_run> ${PROJECT_SOURCE_DIR}/cases)
  # No leak check here: under ASan, LeakSanitizer's tracer crashed (signal 11)
  # stopping the pty-run render's threads in 3 of 4 runs; the render path's
  # leaks are checked by test_render and cli_contract, this test checks its output.
  set_tests_properties(progress_tty PROPERTIES
    ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0;LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/render/lsan.supp:print_suppressions=0")
endif()
