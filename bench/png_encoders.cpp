// PNG encoders on real frames (issue 19, docs/log/rendering-passes.md "PNG frames"):
// libpng + zlib level 1 without filter (the encoder before), libdeflate at
// levels 1-6 with filters None/Sub/Up, libspng (zlib) level 1; time and size
// per frame, three passes each. Not built by CMake (libspng is not a
// dependency); build and run:
//   g++ -O2 bench/png_encoders.cpp -lpng -ldeflate -lspng -lz -o /tmp/png_encoders
//   build/slidelink render cases/fig07_deploy_rotate.json --png-dir /tmp/frames -q
//   /tmp/png_encoders $(ls /tmp/frames/*.png | awk 'NR%4==0')
#include <png.h>
#include <libdeflate.h>
#include <spng.h>
#include <zlib.h>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>
using Clock = std::chrono::steady_clock;
struct Img { int w, h; std::vector<unsigned char> rgb; };
Img readpng(const char* path) {
  FILE* f = fopen(path, "rb");
  png_structp p = png_create_read_struct(PNG_LIBPNG_VER_STRING, 0, 0, 0);
  png_infop i = png_create_info_struct(p);
  png_init_io(p, f); png_read_info(p, i);
  Img im{(int)png_get_image_width(p, i), (int)png_get_image_height(p, i), {}};
  im.rgb.resize((size_t)im.w * im.h * 3);
  for (int y = 0; y < im.h; ++y) png_read_row(p, &im.rgb[(size_t)y * im.w * 3], 0);
  png_destroy_read_struct(&p, &i, 0); fclose(f); return im;
}
struct Mem { std::vector<unsigned char> v; };
static void wr(png_structp p, png_bytep d, png_size_t n) { auto* m = (Mem*)png_get_io_ptr(p); m->v.insert(m->v.end(), d, d + n); }
static void fl(png_structp) {}
size_t libpng_enc(const Img& im, int level, int filter, int strategy) {
  Mem m; m.v.reserve(4 << 20);
  png_structp p = png_create_write_struct(PNG_LIBPNG_VER_STRING, 0, 0, 0);
  png_infop i = png_create_info_struct(p);
  png_set_write_fn(p, &m, wr, fl);
  png_set_compression_level(p, level); png_set_filter(p, 0, filter);
  if (strategy >= 0) png_set_compression_strategy(p, strategy);
  png_set_IHDR(p, i, im.w, im.h, 8, PNG_COLOR_TYPE_RGB, 0, 0, 0);
  png_write_info(p, i);
  for (int y = 0; y < im.h; ++y) png_write_row(p, (png_bytep)&im.rgb[(size_t)y * im.w * 3]);
  png_write_end(p, i); png_destroy_write_struct(&p, &i); return m.v.size();
}
size_t deflate_enc(const Img& im, libdeflate_compressor* c, int filter, std::vector<unsigned char>& raw, std::vector<unsigned char>& out) {
  const size_t row = 1 + 3 * (size_t)im.w; raw.resize(row * im.h);
  for (int y = 0; y < im.h; ++y) {
    unsigned char* d = &raw[y * row]; const unsigned char* s = &im.rgb[(size_t)y * im.w * 3];
    d[0] = filter;
    if (filter == 0) memcpy(d + 1, s, 3 * im.w);
    else if (filter == 2) { const unsigned char* u = y ? s - 3 * im.w : nullptr; for (int x = 0; x < 3 * im.w; ++x) d[1 + x] = s[x] - (u ? u[x] : 0); }
    else if (filter == 1) { for (int x = 0; x < 3 * im.w; ++x) d[1 + x] = s[x] - (x >= 3 ? s[x - 3] : 0); }
  }
  out.resize(libdeflate_zlib_compress_bound(c, raw.size()));
  return libdeflate_zlib_compress(c, raw.data(), raw.size(), out.data(), out.size()) + 57;
}
size_t spng_enc(const Img& im, int level, int filter) {
  spng_ctx* ctx = spng_ctx_new(SPNG_CTX_ENCODER);
  spng_set_option(ctx, SPNG_ENCODE_TO_BUFFER, 1);
  spng_set_option(ctx, SPNG_IMG_COMPRESSION_LEVEL, level);
  spng_set_option(ctx, SPNG_FILTER_CHOICE, filter);
  spng_ihdr ih{}; ih.width = im.w; ih.height = im.h; ih.bit_depth = 8; ih.color_type = SPNG_COLOR_TYPE_TRUECOLOR;
  spng_set_ihdr(ctx, &ih);
  int rc = spng_encode_image(ctx, im.rgb.data(), im.rgb.size(), SPNG_FMT_PNG, SPNG_ENCODE_FINALIZE);
  size_t n = 0; void* buf = spng_get_png_buffer(ctx, &n, &rc); free(buf); spng_ctx_free(ctx); return n;
}
int main(int argc, char** argv) {
  std::vector<Img> imgs;
  for (int a = 1; a < argc; ++a) imgs.push_back(readpng(argv[a]));
  auto bench = [&](const char* name, auto f) {
    for (int rep = 0; rep < 3; ++rep) {
      auto t0 = Clock::now(); size_t bytes = 0;
      for (auto& im : imgs) bytes += f(im);
      double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count() / imgs.size();
      printf("%-36s %7.2f ms/frame %8.1f KB/frame\n", name, ms, bytes / 1024.0 / imgs.size());
    }
  };
  bench("libpng zlib1 none (base)", [](const Img& im) { return libpng_enc(im, 1, PNG_FILTER_NONE, -1); });
  bench("libpng zlib1 up", [](const Img& im) { return libpng_enc(im, 1, PNG_FILTER_UP, -1); });
  bench("libpng zlib1 none RLE", [](const Img& im) { return libpng_enc(im, 1, PNG_FILTER_NONE, Z_RLE); });
  bench("spng zlib1 none", [](const Img& im) { return spng_enc(im, 1, SPNG_FILTER_CHOICE_NONE); });
  std::vector<unsigned char> raw, out;
  for (int lvl : {1, 2, 3, 6}) for (int filt : {0, 1, 2}) {
    libdeflate_compressor* c = libdeflate_alloc_compressor(lvl);
    char name[64]; snprintf(name, sizeof name, "libdeflate %d filter %s", lvl, filt == 0 ? "none" : filt == 1 ? "sub" : "up");
    bench(name, [&](const Img& im) { return deflate_enc(im, c, filt, raw, out); });
    libdeflate_free_compressor(c);
  }
}
