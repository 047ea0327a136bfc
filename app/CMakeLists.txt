find_package(CLI11 REQUIRED)
add_executable(slidelink main.cpp cli.cpp cmd_core.cpp)
target_sources(slidelink PRIVATE cmd_converge.cpp)  # converge, estimate (issue 4)
target_sources(slidelink PRIVATE progress.cpp)  # the progress line (issue 16); the module has its own copy
target_sources(slidelink PRIVATE cmd_sweep.cpp)  # sweep, sweep-run, sweep-collect (issue 17)
target_include_directories(slidelink PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(slidelink PRIVATE slidelink_sweep slidelink_core CLI11::CLI11)
# libstdc++ and libgcc linked in: loading and relocating libstdc++.so was about
# 1.5 ms of every start-up (docs/performance-notes.md). Not under the
# sanitizers, whose runtimes take over operator new.
if(NOT SLIDELINK_SANITIZE AND NOT SLIDELINK_FUZZ)
  target_link_options(slidelink PRIVATE -static-libstdc++ -static-libgcc)
endif()
if(SLIDELINK_RENDER)
  # The drawing commands' command lines are in the executable; their code and
  # the render stack are in libslidelink_draw.so, opened only when they run.
  target_sources(slidelink PRIVATE cmd_draw.cpp)
  target_compile_definitions(slidelink PRIVATE SLIDELINK_HAVE_RENDER)
  target_link_libraries(slidelink PRIVATE ${CMAKE_DL_LIBS})
  add_library(slidelink_draw MODULE cmd_render.cpp)
  target_sources(slidelink_draw PRIVATE progress.cpp cmd_figures.cpp)  # the progress line, figures (issue 16)
  target_compile_definitions(slidelink_draw PRIVATE SLIDELINK_CASES_DIR="${PROJECT_SOURCE_DIR}/cases")
  target_include_directories(slidelink_draw PRIVATE ${PROJECT_SOURCE_DIR})
  # Self-contained: its own copy of the core it calls, and the shared libstdc++
  # the render stack needs; the executable exports nothing and shares no
  # libstdc++ with it. Static archives' symbols stay local to the module.
  target_link_libraries(slidelink_draw PRIVATE slidelink_render slidelink_core CLI11::CLI11)
  target_link_options(slidelink_draw PRIVATE -Wl,--exclude-libs,ALL)
  set_target_properties(slidelink_draw PROPERTIES PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
  add_dependencies(slidelink slidelink_draw)
  # slidelink serve (issue 15): its command line here, the server in the module.
  target_sources(slidelink PRIVATE cmd_serve.cpp)
  target_link_libraries(slidelink_draw PRIVATE slidelink_serve)
  target_sources(slidelink_draw PRIVATE cmd_plot_sweep.cpp)  # plot-sweep (issue 17)
  target_link_libraries(slidelink_draw PRIVATE slidelink_sweep)
endif()
# The executable sits at build/slidelink, where README and CI call it.
set_target_properties(slidelink PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
