#include "render/image.hpp"

#include <algorithm>
#include <cstring>

namespace slidelink::render {

void Image::blit(const Image& src, int x, int y) {
  const int x0 = std::max(0, x), x1 = std::min(width, x + src.width);
  if (x1 <= x0) return;
  for (int row = std::max(0, y); row < std::min(height, y + src.height); ++row)
    std::memcpy(&rgba[(static_cast<std::size_t>(row) * width + x0) * 4],
                &src.rgba[(static_cast<std::size_t>(row - y) * src.width + (x0 - x)) * 4],
                static_cast<std::size_t>(x1 - x0) * 4);
}

}  // namespace slidelink::render
