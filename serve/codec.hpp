#pragma once
// How frames travel to the browser: JPEG through libturbojpeg (the default,
// chosen by measurement: docs/serve.md) or PNG (lossless, slower to encode).

#include <cstdint>
#include <string>
#include <vector>

#include "render/image.hpp"

namespace slidelink::serve {

enum class FrameCodec { jpeg, png };

class FrameEncoder {
 public:
  FrameEncoder(FrameCodec codec, int jpeg_quality);  // quality 1..100; throws render::RenderError
  ~FrameEncoder();
  FrameEncoder(const FrameEncoder&) = delete;
  FrameEncoder& operator=(const FrameEncoder&) = delete;

  // The RGB of `img` (alpha ignored), compressed, into `out`.
  void encode(const render::Image& img, std::string& out);
  const char* mime() const { return codec_ == FrameCodec::jpeg ? "image/jpeg" : "image/png"; }

 private:
  FrameCodec codec_;
  int quality_;
  void* tj_ = nullptr;  // tjhandle
};

// A frame as the change from the one before it (docs/serve.md, "Changed
// tiles"): the 32x32 tiles whose pixels differ, runs of them along a row
// merged into one rectangle, sent as raw RGBA under HTTP's deflate. The
// page puts them on its canvas with putImageData: no image decoder (Chromium's
// took 25-34 ms a 720p JPEG here, libjpeg-turbo 2 ms) on the way.
inline constexpr int kTile = 32;  // [px]

struct TileRect {
  std::uint16_t x = 0, y = 0, w = 0, h = 0;  // [px]
};

// The rectangles where `now` differs from `before` (same size, else throws).
std::vector<TileRect> changed_tiles(const render::Image& before, const render::Image& now);

// The tiles' message, deflated (zlib format, level 1: Content-Encoding: deflate):
// "SLT1", u32 width, u32 height, u32 count, count x (u16 x, y, w, h), then each
// rectangle's RGBA rows, top first; little-endian.
void encode_tiles(const render::Image& now, const std::vector<TileRect>& rects, std::string& out);
inline constexpr const char* kTilesMime = "application/x-slidelink-tiles";

}  // namespace slidelink::serve
