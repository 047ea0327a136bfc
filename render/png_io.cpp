#include "render/png_io.hpp"

#include <png.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "render/temp_path.hpp"

namespace slidelink::render {

namespace {

struct File {
  std::FILE* f = nullptr;
  ~File() {
    if (f) std::fclose(f);
  }
};

[[noreturn]] void png_error_cb(png_structp png, png_const_charp msg) {
  auto* where = static_cast<std::string*>(png_get_error_ptr(png));
  if (where) *where = msg;
  png_longjmp(png, 1);
}
void png_warning_cb(png_structp, png_const_charp) {}

// The setjmp frames hold only plain data: no C++ destructor is skipped.
bool write_rows(std::FILE* f, const Image& img, std::vector<std::uint8_t>& rgb, std::string& err) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &err, png_error_cb, png_warning_cb);
  if (!png) return err = "png_create_write_struct failed", false;
  png_infop info = png_create_info_struct(png);
  if (!info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, f);
  png_set_compression_level(png, 1);
  png_set_filter(png, 0, PNG_FILTER_NONE);
  png_set_IHDR(png, info, static_cast<png_uint_32>(img.width), static_cast<png_uint_32>(img.height), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < img.height; ++y) {
    const std::uint8_t* src = &img.rgba[static_cast<std::size_t>(y) * img.width * 4];
    for (int x = 0; x < img.width; ++x) std::memcpy(&rgb[3 * x], &src[4 * x], 3);
    png_write_row(png, rgb.data());
  }
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return true;
}

bool read_rows(std::FILE* f, Image& img, std::string& err) {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &err, png_error_cb, png_warning_cb);
  if (!png) return err = "png_create_read_struct failed", false;
  png_infop info = png_create_info_struct(png);
  if (!info || setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_init_io(png, f);
  png_read_info(png, info);
  const int w = static_cast<int>(png_get_image_width(png, info));
  const int h = static_cast<int>(png_get_image_height(png, info));
  png_set_expand(png);
  png_set_strip_16(png);
  png_set_gray_to_rgb(png);
  png_set_add_alpha(png, 0xff, PNG_FILLER_AFTER);
  png_read_update_info(png, info);
  img = Image(w, h);
  for (int y = 0; y < h; ++y) png_read_row(png, &img.rgba[static_cast<std::size_t>(y) * w * 4], nullptr);
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

}  // namespace

void write_png(const std::string& path, const Image& img) {
  if (img.width <= 0 || img.height <= 0) throw RenderError("write_png: empty image");
  AtomicPath tmp(path, ".png");
  std::string err = "unknown libpng error";
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(img.width) * 3);  // one row, RGB
  {
    File f{std::fopen(tmp.temp().c_str(), "wb")};
    if (!f.f) throw RenderError("cannot create " + path + ": " + std::strerror(errno));
    if (!write_rows(f.f, img, rgb, err)) throw RenderError("writing " + path + ": " + err);
    const int rc = std::fclose(f.f);
    f.f = nullptr;
    if (rc != 0) throw RenderError("writing " + path + ": " + std::strerror(errno));
  }
  commit_or_throw(tmp);
}

std::string encode_png(const Image& img) {
  if (img.width <= 0 || img.height <= 0) throw RenderError("encode_png: empty image");
  char* data = nullptr;
  std::size_t size = 0;
  std::string err = "unknown libpng error";
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(img.width) * 3);
  std::FILE* f = ::open_memstream(&data, &size);
  if (!f) throw RenderError(std::string("encode_png: ") + std::strerror(errno));
  const bool ok = write_rows(f, img, rgb, err);
  std::fclose(f);  // sets data and size
  std::string out = ok && data ? std::string(data, size) : std::string();
  std::free(data);
  if (!ok) throw RenderError("encode_png: " + err);
  return out;
}

Image read_png(const std::string& path) {
  File f{std::fopen(path.c_str(), "rb")};
  if (!f.f) throw RenderError("cannot open " + path + ": " + std::strerror(errno));
  Image img;
  std::string err = "unknown libpng error";
  if (!read_rows(f.f, img, err)) throw RenderError("reading " + path + ": " + err);
  return img;
}

}  // namespace slidelink::render
