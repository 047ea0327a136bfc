# slidelink sweep end to end (issue 17): sweep_test.sh MODE. parallel and slurm
# skip (77) without GNU parallel / Slurm unless SLIDELINK_REQUIRE_CLUSTER is set (CI).
foreach(mode local resume parallel slurm)
  add_test(NAME sweep.${mode}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.sh ${mode} $<TARGET_FILE:slidelink> ${CMAKE_CURRENT_SOURCE_DIR}/grid.json)
  # plot-sweep opens the render stack, whose libraries leak at exit under LeakSanitizer.
  set_tests_properties(sweep.${mode} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/render/lsan.supp:print_suppressions=0")
endforeach()
