#include "serve/codec.hpp"

#include <turbojpeg.h>
#include <zlib.h>

#include <algorithm>
#include <cstring>

#include "render/png_io.hpp"

namespace slidelink::serve {

FrameEncoder::FrameEncoder(FrameCodec codec, int jpeg_quality) : codec_(codec), quality_(jpeg_quality) {
  if (quality_ < 1 || quality_ > 100) throw render::RenderError("JPEG quality must be in [1, 100]");
  if (codec_ == FrameCodec::jpeg) {
    tj_ = tjInitCompress();
    if (!tj_) throw render::RenderError(std::string("libturbojpeg: ") + tjGetErrorStr());
  }
}

FrameEncoder::~FrameEncoder() {
  if (tj_) tjDestroy(tj_);
}

void FrameEncoder::encode(const render::Image& img, std::string& out) {
  if (codec_ == FrameCodec::png) {
    out = render::encode_png(img);
    return;
  }
  // 4:2:0 with the fast DCT: a third less time than 4:4:4 at 720p; the
  // panel's text stays legible at quality 85 (docs/serve.md).
  unsigned char* buf = nullptr;
  unsigned long size = 0;
  if (tjCompress2(tj_, img.rgba.data(), img.width, 0, img.height, TJPF_RGBX, &buf, &size, TJSAMP_420, quality_,
                  TJFLAG_FASTDCT) != 0) {
    const std::string err = tjGetErrorStr2(tj_);
    tjFree(buf);
    throw render::RenderError("libturbojpeg: " + err);
  }
  out.assign(reinterpret_cast<const char*>(buf), size);
  tjFree(buf);
}

std::vector<TileRect> changed_tiles(const render::Image& before, const render::Image& now) {
  if (before.width != now.width || before.height != now.height)
    throw render::RenderError("changed_tiles: the frames differ in size");
  std::vector<TileRect> out;
  const int W = now.width, H = now.height, cols = (W + kTile - 1) / kTile;
  std::vector<char> dirty(static_cast<std::size_t>(cols));
  const std::size_t stride = static_cast<std::size_t>(W) * 4;
  for (int ty = 0; ty < H; ty += kTile) {
    const int th = std::min(kTile, H - ty);
    std::fill(dirty.begin(), dirty.end(), 0);
    for (int y = ty; y < ty + th; ++y) {
      const std::uint8_t* a = before.rgba.data() + y * stride;
      const std::uint8_t* b = now.rgba.data() + y * stride;
      for (int c = 0; c < cols; ++c) {
        if (dirty[c]) continue;
        const int x0 = c * kTile, n = std::min(kTile, W - x0) * 4;
        dirty[c] = std::memcmp(a + x0 * 4, b + x0 * 4, static_cast<std::size_t>(n)) != 0;
      }
    }
    for (int c = 0; c < cols;) {
      if (!dirty[c]) {
        ++c;
        continue;
      }
      int e = c;
      while (e < cols && dirty[e]) ++e;
      const int x0 = c * kTile, x1 = std::min(W, e * kTile);
      out.push_back(TileRect{static_cast<std::uint16_t>(x0), static_cast<std::uint16_t>(ty),
                             static_cast<std::uint16_t>(x1 - x0), static_cast<std::uint16_t>(th)});
      c = e;
    }
  }
  return out;
}

namespace {

void put32(std::string& s, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s += static_cast<char>((v >> (8 * i)) & 0xff);
}
void put16(std::string& s, std::uint16_t v) {
  s += static_cast<char>(v & 0xff);
  s += static_cast<char>(v >> 8);
}

}  // namespace

void encode_tiles(const render::Image& now, const std::vector<TileRect>& rects, std::string& out) {
  std::string raw = "SLT1";
  std::size_t px = 0;
  for (const TileRect& r : rects) px += static_cast<std::size_t>(r.w) * r.h;
  raw.reserve(16 + 8 * rects.size() + 4 * px);
  put32(raw, static_cast<std::uint32_t>(now.width));
  put32(raw, static_cast<std::uint32_t>(now.height));
  put32(raw, static_cast<std::uint32_t>(rects.size()));
  for (const TileRect& r : rects) put16(raw, r.x), put16(raw, r.y), put16(raw, r.w), put16(raw, r.h);
  for (const TileRect& r : rects)
    for (int y = r.y; y < r.y + r.h; ++y)
      raw.append(reinterpret_cast<const char*>(now.rgba.data() + (static_cast<std::size_t>(y) * now.width + r.x) * 4),
                 static_cast<std::size_t>(r.w) * 4);
  uLongf n = compressBound(static_cast<uLong>(raw.size()));
  out.resize(n);
  if (compress2(reinterpret_cast<Bytef*>(out.data()), &n, reinterpret_cast<const Bytef*>(raw.data()),
                static_cast<uLong>(raw.size()), 1) != Z_OK)
    throw render::RenderError("zlib: compress2 failed");
  out.resize(n);
}

}  // namespace slidelink::serve
