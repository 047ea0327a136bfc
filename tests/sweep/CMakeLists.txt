# slidelink sweep end to end (issue 17): sweep_test.sh MODE. parallel and slurm
# skip (77) without GNU parallel / Slurm unless SLIDELINK_REQUIRE_CLUSTER is set (CI).
foreach(mode local resume guard parallel slurm)
  add_test(NAME sweep.${mode}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.sh ${mode} $<TARGET_FILE:slidelink> ${CMAKE_CURRENT_SOURCE_DIR}/grid.json)
  # plot-sweep opens the render stack, whose libraries leak at exit under LeakSanitizer.
  set_tests_properties(sweep.${mode} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/render/lsan.supp:print_suppressions=0")
endforeach()

# plot-sweep's colours for more groups than the plot's 8 (issue 33).
add_executable(test_sweep_plot test_sweep_plot.cpp)
target_link_libraries(test_sweep_plot PRIVATE slidelink_sweep doctest::doctest)
target_include_directories(test_sweep_plot PRIVATE ${PROJECT_SOURCE_DIR})
add_test(NAME sweep.plot_colours COMMAND test_sweep_plot)
