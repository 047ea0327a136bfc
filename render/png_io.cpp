#include "render/png_io.hpp"

#include <immintrin.h>
#include <libdeflate.h>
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

// One compressor per thread that writes PNGs (it holds ~0.5 MB of tables).
struct Compressor {
  libdeflate_compressor* c = libdeflate_alloc_compressor(1);  // level: docs/log/rendering-passes.md, "PNG frames"
  ~Compressor() { libdeflate_free_compressor(c); }
};
libdeflate_compressor* thread_compressor() {
  thread_local Compressor k;
  if (!k.c) throw RenderError("PNG: out of memory (libdeflate)");
  return k.c;
}

void put32(std::uint8_t* p, std::uint32_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 24), p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8), p[3] = static_cast<std::uint8_t>(v);
}
// length, type, data, CRC of type + data: 12 + n bytes at p.
void chunk(std::uint8_t* p, const char* type, const std::uint8_t* data, std::uint32_t n) {
  put32(p, n);
  std::memcpy(p + 4, type, 4);
  if (n) std::memcpy(p + 8, data, n);
  put32(p + 8 + n, libdeflate_crc32(0, p + 4, n + 4));
}

}  // namespace

namespace {

// RGBA -> RGB, 4 pixels per shuffle. Stores 16 bytes for 12: the caller
// leaves at least 4 bytes of the row after each (the tail is scalar).
__attribute__((target("ssse3"))) std::size_t pack_ssse3(const std::uint8_t* src, std::uint8_t* dst, std::size_t w) {
  const __m128i rgb = _mm_setr_epi8(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1);
  std::size_t x = 0;
  for (; x + 6 <= w; x += 4, src += 16, dst += 12)
    _mm_storeu_si128(reinterpret_cast<__m128i*>(dst),
                     _mm_shuffle_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(src)), rgb));
  return x;
}

}  // namespace

void pack_png_rows(const Image& img, PngRows& rows) {
  static const bool ssse3 = __builtin_cpu_supports("ssse3");
  const std::size_t w = static_cast<std::size_t>(img.width), h = static_cast<std::size_t>(img.height);
  const std::size_t row = 1 + 3 * w;  // filter byte + RGB
  rows.width = img.width, rows.height = img.height;
  rows.data.resize(row * h);
  for (std::size_t y = 0; y < h; ++y) {
    const std::uint8_t* src = &img.rgba[y * w * 4];
    std::uint8_t* dst = &rows.data[y * row];
    *dst++ = 0;  // filter None: the fastest at this file size (docs/performance.md)
    std::size_t x = 0;
    if (ssse3) {
      x = pack_ssse3(src, dst, w);
      src += 4 * x, dst += 3 * x;
    }
    for (; x < w; ++x, src += 4, dst += 3) dst[0] = src[0], dst[1] = src[1], dst[2] = src[2];
  }
}

std::size_t encode_png_rows(const PngRows& rows, ByteBuffer& buf) {
  libdeflate_compressor* c = thread_compressor();
  const std::size_t bound = libdeflate_zlib_compress_bound(c, rows.data.size());
  constexpr std::size_t head = 8 + 25 + 8;  // signature, IHDR chunk, IDAT's length and type
  if (buf.size() < head + bound + 4 + 12) buf.resize(head + bound + 4 + 12);
  std::uint8_t* p = buf.data();
  static const std::uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::memcpy(p, sig, 8);
  std::uint8_t ihdr[13];
  put32(ihdr, static_cast<std::uint32_t>(rows.width));
  put32(ihdr + 4, static_cast<std::uint32_t>(rows.height));
  ihdr[8] = 8, ihdr[9] = 2, ihdr[10] = 0, ihdr[11] = 0, ihdr[12] = 0;  // 8-bit RGB, deflate, filters, no interlace
  chunk(p + 8, "IHDR", ihdr, 13);
  const std::size_t z = libdeflate_zlib_compress(c, rows.data.data(), rows.data.size(), p + head, bound);
  if (z == 0 || z > 0x7fffffffu) throw RenderError("PNG: compression failed");
  put32(p + head - 8, static_cast<std::uint32_t>(z));  // one IDAT chunk
  std::memcpy(p + head - 4, "IDAT", 4);
  put32(p + head + z, libdeflate_crc32(0, p + head - 4, z + 4));
  chunk(p + head + z + 4, "IEND", nullptr, 0);
  return head + z + 4 + 12;
}

void write_file_or_throw(const std::string& path, const std::uint8_t* bytes, std::size_t n) {
  AtomicPath tmp(path, ".png");
  {
    File f{std::fopen(tmp.temp().c_str(), "wb")};
    if (!f.f) throw RenderError("cannot create " + path + ": " + std::strerror(errno));
    const bool wrote = std::fwrite(bytes, 1, n, f.f) == n;
    const int rc = std::fclose(f.f);
    f.f = nullptr;
    if (!wrote || rc != 0) throw RenderError("writing " + path + ": " + std::strerror(errno));
  }
  commit_or_throw(tmp);
}

namespace {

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
  thread_local PngRows rows;                    // reused: a frame sequence writes many
  thread_local ByteBuffer bytes;
  pack_png_rows(img, rows);
  write_file_or_throw(path, bytes.data(), encode_png_rows(rows, bytes));
}

std::string encode_png(const Image& img) {
  if (img.width <= 0 || img.height <= 0) throw RenderError("encode_png: empty image");
  PngRows rows;
  ByteBuffer bytes;
  pack_png_rows(img, rows);
  const std::size_t n = encode_png_rows(rows, bytes);
  return std::string(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n));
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
