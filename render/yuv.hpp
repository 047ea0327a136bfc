#pragma once
// RGBA (full range) -> planar yuv420p, BT.709 matrix, limited range: the
// conversion the MP4 writer uses and tags. Even width and height.

#include <cstdint>

namespace slidelink::render {

void rgba_to_yuv420p_bt709(const std::uint8_t* rgba, int w, int h, std::uint8_t* y, int y_stride,
                           std::uint8_t* u, int u_stride, std::uint8_t* v, int v_stride);

}  // namespace slidelink::render
