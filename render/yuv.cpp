#include "render/yuv.hpp"

#include <cstddef>

namespace slidelink::render {

// RGBA (full range) -> yuv420p, BT.709 matrix, limited range (Y 16-235, C
// 16-240), chroma from the 2x2 mean. Fixed point Q16; faster than
// libswscale's generic unscaled path (docs/performance-notes.md), and exactly the tagged conversion.
void rgba_to_yuv420p_bt709(const std::uint8_t* rgba, int w, int h, std::uint8_t* py, int sy, std::uint8_t* pu,
                           int su, std::uint8_t* pv, int sv) {
  constexpr int yr = 11966, yg = 40254, yb = 4064;     // 219/255 * (0.2126, 0.7152, 0.0722) * 2^16
  constexpr int ur = -6596, ug = -22189, ub = 28785;   // 224/255 * (-Kr, -Kg, 1-Kb) / (2 (1-Kb)) * 2^16
  constexpr int vr = 28785, vg = -26145, vb = -2639;   // 224/255 * (1-Kr, -Kg, -Kb) / (2 (1-Kr)) * 2^16
  for (int y = 0; y < h; y += 2) {
    const std::uint8_t* r0 = rgba + static_cast<std::size_t>(y) * w * 4;
    const std::uint8_t* r1 = r0 + static_cast<std::size_t>(w) * 4;
    std::uint8_t* Y0 = py + static_cast<std::ptrdiff_t>(y) * sy;
    std::uint8_t* Y1 = Y0 + sy;
    std::uint8_t* U = pu + static_cast<std::ptrdiff_t>(y / 2) * su;
    std::uint8_t* V = pv + static_cast<std::ptrdiff_t>(y / 2) * sv;
    for (int x = 0; x < w; ++x) {
      const std::uint8_t* a = r0 + 4 * x;
      const std::uint8_t* b = r1 + 4 * x;
      Y0[x] = static_cast<std::uint8_t>((yr * a[0] + yg * a[1] + yb * a[2] + (16 << 16) + (1 << 15)) >> 16);
      Y1[x] = static_cast<std::uint8_t>((yr * b[0] + yg * b[1] + yb * b[2] + (16 << 16) + (1 << 15)) >> 16);
    }
    for (int x = 0; x < w / 2; ++x) {
      const std::uint8_t* a = r0 + 8 * x;
      const std::uint8_t* b = r1 + 8 * x;
      const int R = a[0] + a[4] + b[0] + b[4], G = a[1] + a[5] + b[1] + b[5], B = a[2] + a[6] + b[2] + b[6];
      U[x] = static_cast<std::uint8_t>((ur * R + ug * G + ub * B + (512 << 16) + (1 << 17)) >> 18);
      V[x] = static_cast<std::uint8_t>((vr * R + vg * G + vb * B + (512 << 16) + (1 << 17)) >> 18);
    }
  }
}

}  // namespace slidelink::render
