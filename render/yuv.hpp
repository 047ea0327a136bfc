#pragma once
// RGBA (full range) -> planar yuv420p, BT.709 matrix, limited range: the
// conversion the MP4 writer uses and tags. Even width and height.

#include <cstdint>

namespace slidelink::render {

// AVX2 where the CPU has it (about 5x faster, docs/performance.md), the same bytes either way.
void rgba_to_yuv420p_bt709(const std::uint8_t* rgba, int w, int h, std::uint8_t* y, int y_stride,
                           std::uint8_t* u, int u_stride, std::uint8_t* v, int v_stride);
// The portable loop alone, which the fast path must match byte for byte (tests).
void rgba_to_yuv420p_bt709_reference(const std::uint8_t* rgba, int w, int h, std::uint8_t* y, int y_stride,
                                     std::uint8_t* u, int u_stride, std::uint8_t* v, int v_stride);

}  // namespace slidelink::render
