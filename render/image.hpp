#pragma once
// An 8-bit RGBA image, rows top to bottom. The unit every writer consumes.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace slidelink::render {

// Every failure inside render/ (no font, no encoder, I/O, GL) is one of these.
class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Rgba {
  std::uint8_t r = 0, g = 0, b = 0, a = 255;
};

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;  // width*height*4 bytes, row-major, top row first

  Image() = default;
  Image(int w, int h) : width(w), height(h), rgba(static_cast<std::size_t>(w) * h * 4, 0) {}
  Rgba at(int x, int y) const {
    const std::uint8_t* p = &rgba[(static_cast<std::size_t>(y) * width + x) * 4];
    return {p[0], p[1], p[2], p[3]};
  }
  void set(int x, int y, Rgba c) {
    std::uint8_t* p = &rgba[(static_cast<std::size_t>(y) * width + x) * 4];
    p[0] = c.r, p[1] = c.g, p[2] = c.b, p[3] = c.a;
  }
  // Copies `src` with its top-left corner at (x, y); clipped to this image.
  void blit(const Image& src, int x, int y);
};

// Squared RGB distance, for tests and colour lookups.
inline int colour_distance2(Rgba a, Rgba b) {
  const int dr = a.r - b.r, dg = a.g - b.g, db = a.b - b.b;
  return dr * dr + dg * dg + db * db;
}

}  // namespace slidelink::render
