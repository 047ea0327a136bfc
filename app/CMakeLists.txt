find_package(CLI11 REQUIRED)
add_executable(slidelink main.cpp cli.cpp cmd_core.cpp)
target_sources(slidelink PRIVATE cmd_converge.cpp)  # converge, estimate (issue 4)
target_include_directories(slidelink PRIVATE ${PROJECT_SOURCE_DIR})
# All of core, exported: the render module (below) resolves its core calls
# against the executable instead of carrying a second copy.
target_link_libraries(slidelink PRIVATE slidelink_core CLI11::CLI11)
target_link_options(slidelink PRIVATE -Wl,--whole-archive $<TARGET_FILE:slidelink_core> -Wl,--no-whole-archive)
set_target_properties(slidelink PROPERTIES ENABLE_EXPORTS ON)
if(SLIDELINK_RENDER)
  # The drawing commands' command lines are in the executable; their code and
  # the render stack are in libslidelink_draw.so, opened only when they run.
  target_sources(slidelink PRIVATE cmd_draw.cpp)
  target_compile_definitions(slidelink PRIVATE SLIDELINK_HAVE_RENDER)
  target_link_libraries(slidelink PRIVATE ${CMAKE_DL_LIBS})
  add_library(slidelink_draw MODULE cmd_render.cpp)
  target_include_directories(slidelink_draw PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(slidelink_draw PRIVATE slidelink_render CLI11::CLI11)
  set_target_properties(slidelink_draw PROPERTIES PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
  add_dependencies(slidelink slidelink_draw)
endif()
# The executable sits at build/slidelink, where README and CI call it.
set_target_properties(slidelink PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
