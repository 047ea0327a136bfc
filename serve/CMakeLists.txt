# serve: `slidelink serve` (issue 15), the live scene and its Dear ImGui
# controls in a browser. HTTP by Debian's libcpp-httplib-dev, frames as JPEG
# by libturbojpeg0-dev (or PNG). Linked into the render module only.
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)  # the changed tiles' deflate (codec.cpp)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
pkg_check_modules(SERVE_IMGUI REQUIRED IMPORTED_TARGET imgui)
add_library(slidelink_serve STATIC server.cpp session.cpp panel.cpp input.cpp codec.cpp page.cpp guard.cpp)
set_source_files_properties(server.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)  # httplib.h's <resolv.h> (server.cpp)
target_include_directories(slidelink_serve PUBLIC ${PROJECT_SOURCE_DIR})
set_target_properties(slidelink_serve PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(slidelink_serve
  PUBLIC slidelink_render slidelink_core
  PRIVATE PkgConfig::HTTPLIB PkgConfig::TURBOJPEG PkgConfig::SERVE_IMGUI ZLIB::ZLIB Threads::Threads)
