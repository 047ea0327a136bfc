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

// Puts buffers of 2 MB and more on transparent huge pages (madvise): a
// frame's 3.7 MB then costs 2 first-touch page faults instead of 900, which
// at ~9 us each on this VM were a fifth of a short render's start-up
// (docs/log/rendering-passes.md, "Second pass", start-up). Smaller ones come from operator new.
template <class T>
struct BigPageAllocator {
  using value_type = T;
  BigPageAllocator() = default;
  template <class U>
  BigPageAllocator(const BigPageAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) { return static_cast<T*>(big_page_alloc(n * sizeof(T))); }
  void deallocate(T* p, std::size_t n) noexcept { big_page_free(p, n * sizeof(T)); }
  template <class U>
  bool operator==(const BigPageAllocator<U>&) const noexcept { return true; }
  static void* big_page_alloc(std::size_t bytes);
  static void big_page_free(void* p, std::size_t bytes) noexcept;
};
// Pixel and file buffers of frames.
using ByteBuffer = std::vector<std::uint8_t, BigPageAllocator<std::uint8_t>>;

struct Rgba {
  std::uint8_t r = 0, g = 0, b = 0, a = 255;
};

struct Image {
  int width = 0, height = 0;
  ByteBuffer rgba;  // width*height*4 bytes, row-major, top row first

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
