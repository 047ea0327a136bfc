# libFuzzer targets (issue 13): built with clang by tools/fuzz.sh, never by
# the default g++ build. Each target turns bytes into input of one entry
# point; anything but a clean answer (a crash, an uncaught exception, a leak,
# a UBSan report) is a finding.
foreach(t fuzz_load fuzz_set)
  add_executable(${t} ${t}.cpp)
  target_link_libraries(${t} PRIVATE slidelink_core)
  target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${t} PRIVATE SLIDELINK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()

# The command line: the app's sources without render (fuzz builds have none).
find_package(CLI11 REQUIRED)
add_executable(fuzz_cli fuzz_cli.cpp ${PROJECT_SOURCE_DIR}/app/cli.cpp ${PROJECT_SOURCE_DIR}/app/cmd_core.cpp
               ${PROJECT_SOURCE_DIR}/app/cmd_converge.cpp ${PROJECT_SOURCE_DIR}/app/progress.cpp
               ${PROJECT_SOURCE_DIR}/app/cmd_sweep.cpp)
target_link_libraries(fuzz_cli PRIVATE slidelink_sweep slidelink_core CLI11::CLI11)
target_include_directories(fuzz_cli PRIVATE ${PROJECT_SOURCE_DIR})
target_link_options(fuzz_cli PRIVATE -fsanitize=fuzzer)
target_compile_definitions(fuzz_cli PRIVATE SLIDELINK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
