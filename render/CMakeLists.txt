# render: offscreen scene, overlay, PNG/MP4 writers, plots. Depends on core only
# (core never depends on it). Debian packages: libosmesa6-dev libimgui-dev
# libstb-dev libx264-dev libpng-dev libdeflate-dev fonts-dejavu-core
# (libavcodec-dev libavformat-dev libswscale-dev: the tests' and benchmarks').
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(PNG REQUIRED)
# OSMesa only: linking libGL as well sends GL calls to the wrong library.
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
# Debian's libimgui.a (1.86); its imgui.pc pulls libstb for stb_truetype.
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
pkg_check_modules(X264 REQUIRED IMPORTED_TARGET x264)
# PNG frames' deflate (png_io.cpp; libpng still reads PNGs).
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)

add_library(slidelink_render STATIC
  image.cpp canvas.cpp png_io.cpp png_sequence.cpp mp4_sink.cpp mp4_file.cpp yuv.cpp
  run_record.cpp scene.cpp animation.cpp plot.cpp contact_sheet.cpp
  figure_scene.cpp)  # the mechanism pictures of `slidelink figures` (issue 16)
target_include_directories(slidelink_render PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(slidelink_render PRIVATE
  SLIDELINK_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
# Core's headers only: whatever links render links core too (the render
# module its own copy, app/CMakeLists.txt).
set_target_properties(slidelink_render PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(slidelink_render
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::OSMESA PkgConfig::IMGUI PkgConfig::LIBDEFLATE PNG::PNG Threads::Threads ${CMAKE_DL_LIBS})
# x264's header only: mp4_sink.cpp opens libx264 with dlopen when an MP4 is
# written, so PNG-only runs never load it (docs/performance.md).
target_include_directories(slidelink_render PRIVATE
  $<TARGET_PROPERTY:PkgConfig::X264,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_options(slidelink_render PRIVATE
  $<TARGET_PROPERTY:PkgConfig::X264,INTERFACE_COMPILE_OPTIONS>)
