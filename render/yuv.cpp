#include "render/yuv.hpp"

#include <cstddef>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define SLIDELINK_YUV_AVX2 1
#endif

namespace slidelink::render {

namespace {

// RGBA (full range) -> yuv420p, BT.709 matrix, limited range (Y 16-235, C
// 16-240), chroma from the 2x2 mean. Fixed point Q16: exactly the tagged conversion.
constexpr int yr = 11966, yg = 40254, yb = 4064;     // 219/255 * (0.2126, 0.7152, 0.0722) * 2^16
constexpr int ur = -6596, ug = -22189, ub = 28785;   // 224/255 * (-Kr, -Kg, 1-Kb) / (2 (1-Kb)) * 2^16
constexpr int vr = 28785, vg = -26145, vb = -2639;   // 224/255 * (1-Kr, -Kg, -Kb) / (2 (1-Kr)) * 2^16

// Columns [x0, w) of one row pair.
void rows_scalar(const std::uint8_t* r0, const std::uint8_t* r1, int x0, int w, std::uint8_t* Y0, std::uint8_t* Y1,
                 std::uint8_t* U, std::uint8_t* V) {
  for (int x = x0; x < w; ++x) {
    const std::uint8_t* a = r0 + 4 * x;
    const std::uint8_t* b = r1 + 4 * x;
    Y0[x] = static_cast<std::uint8_t>((yr * a[0] + yg * a[1] + yb * a[2] + (16 << 16) + (1 << 15)) >> 16);
    Y1[x] = static_cast<std::uint8_t>((yr * b[0] + yg * b[1] + yb * b[2] + (16 << 16) + (1 << 15)) >> 16);
  }
  for (int x = x0 / 2; x < w / 2; ++x) {
    const std::uint8_t* a = r0 + 8 * x;
    const std::uint8_t* b = r1 + 8 * x;
    const int R = a[0] + a[4] + b[0] + b[4], G = a[1] + a[5] + b[1] + b[5], B = a[2] + a[6] + b[2] + b[6];
    U[x] = static_cast<std::uint8_t>((ur * R + ug * G + ub * B + (512 << 16) + (1 << 17)) >> 18);
    V[x] = static_cast<std::uint8_t>((vr * R + vg * G + vb * B + (512 << 16) + (1 << 17)) >> 18);
  }
}

#ifdef SLIDELINK_YUV_AVX2
#define AVX2_FN __attribute__((target("avx2"), always_inline)) inline

AVX2_FN __m256i low_pairs(__m256i px) { return _mm256_and_si256(px, _mm256_set1_epi32(0x00ff00ff)); }  // (R, B)
AVX2_FN __m256i high_pairs(__m256i px) { return low_pairs(_mm256_srli_epi32(px, 8)); }                // (G, A)

// Y of 8 pixels as int32.
AVX2_FN __m256i luma(__m256i px) {
  const __m256i rb = _mm256_madd_epi16(low_pairs(px), _mm256_set1_epi32((yb << 16) | yr));
  const __m256i g2 = _mm256_madd_epi16(high_pairs(px), _mm256_set1_epi32(yg / 2));  // yg = 2 * 20127 exceeds int16
  const __m256i s = _mm256_add_epi32(rb, _mm256_slli_epi32(g2, 1));
  return _mm256_srai_epi32(_mm256_add_epi32(s, _mm256_set1_epi32((16 << 16) + (1 << 15))), 16);
}

// 32 int32 in [0, 255] to 32 bytes in order (undoing the packs' lane interleave).
AVX2_FN __m256i pack_bytes(__m256i a, __m256i b, __m256i c, __m256i d) {
  const __m256i p = _mm256_packus_epi16(_mm256_packus_epi32(a, b), _mm256_packus_epi32(c, d));
  return _mm256_permutevar8x32_epi32(p, _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7));
}

// One chroma plane's weights of 8 pixels, both rows summed per pixel (int32).
AVX2_FN __m256i chroma_weights(__m256i rb, __m256i ga, int cr, int cg, int cb) {
  return _mm256_add_epi32(_mm256_madd_epi16(rb, _mm256_set1_epi32((cb << 16) | (cr & 0xffff))),
                          _mm256_madd_epi16(ga, _mm256_set1_epi32(cg & 0xffff)));
}

// 16 pixels' weights -> 8 samples in order (adjacent pixels added: linear, so exact).
AVX2_FN __m256i chroma(__m256i a, __m256i b) {
  const __m256i h = _mm256_permutevar8x32_epi32(_mm256_hadd_epi32(a, b), _mm256_setr_epi32(0, 1, 4, 5, 2, 3, 6, 7));
  return _mm256_srai_epi32(_mm256_add_epi32(h, _mm256_set1_epi32((512 << 16) + (1 << 17))), 18);
}

// The same integer arithmetic as rows_scalar, 32 pixels a step: every output
// byte equal (tested). Returns the first column left to the scalar loop.
__attribute__((target("avx2"))) int rows_avx2(const std::uint8_t* r0, const std::uint8_t* r1, int w, std::uint8_t* Y0,
                                              std::uint8_t* Y1, std::uint8_t* U, std::uint8_t* V) {
  int x = 0;
  for (; x + 32 <= w; x += 32) {
    __m256i p0[4], p1[4], u[4], v[4];
    for (int i = 0; i < 4; ++i) {
      p0[i] = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(r0 + 4 * (x + 8 * i)));
      p1[i] = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(r1 + 4 * (x + 8 * i)));
      const __m256i rb = _mm256_add_epi16(low_pairs(p0[i]), low_pairs(p1[i]));
      const __m256i ga = _mm256_add_epi16(high_pairs(p0[i]), high_pairs(p1[i]));
      u[i] = chroma_weights(rb, ga, ur, ug, ub);
      v[i] = chroma_weights(rb, ga, vr, vg, vb);
    }
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(Y0 + x), pack_bytes(luma(p0[0]), luma(p0[1]), luma(p0[2]), luma(p0[3])));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(Y1 + x), pack_bytes(luma(p1[0]), luma(p1[1]), luma(p1[2]), luma(p1[3])));
    const __m256i z = _mm256_setzero_si256();  // 16 samples fill the first 16 bytes
    const __m256i us = pack_bytes(chroma(u[0], u[1]), chroma(u[2], u[3]), z, z);
    const __m256i vs = pack_bytes(chroma(v[0], v[1]), chroma(v[2], v[3]), z, z);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(U + x / 2), _mm256_castsi256_si128(us));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(V + x / 2), _mm256_castsi256_si128(vs));
  }
  return x;
}
#endif

}  // namespace

void rgba_to_yuv420p_bt709_reference(const std::uint8_t* rgba, int w, int h, std::uint8_t* py, int sy,
                                     std::uint8_t* pu, int su, std::uint8_t* pv, int sv) {
  for (int y = 0; y < h; y += 2) {
    const std::uint8_t* r0 = rgba + static_cast<std::size_t>(y) * w * 4;
    std::uint8_t* Y0 = py + static_cast<std::ptrdiff_t>(y) * sy;
    rows_scalar(r0, r0 + static_cast<std::size_t>(w) * 4, 0, w, Y0, Y0 + sy, pu + static_cast<std::ptrdiff_t>(y / 2) * su,
                pv + static_cast<std::ptrdiff_t>(y / 2) * sv);
  }
}

void rgba_to_yuv420p_bt709(const std::uint8_t* rgba, int w, int h, std::uint8_t* py, int sy, std::uint8_t* pu,
                           int su, std::uint8_t* pv, int sv) {
#ifdef SLIDELINK_YUV_AVX2
  static const bool avx2 = __builtin_cpu_supports("avx2");
#else
  constexpr bool avx2 = false;
#endif
  for (int y = 0; y < h; y += 2) {
    const std::uint8_t* r0 = rgba + static_cast<std::size_t>(y) * w * 4;
    const std::uint8_t* r1 = r0 + static_cast<std::size_t>(w) * 4;
    std::uint8_t* Y0 = py + static_cast<std::ptrdiff_t>(y) * sy;
    std::uint8_t* U = pu + static_cast<std::ptrdiff_t>(y / 2) * su;
    std::uint8_t* V = pv + static_cast<std::ptrdiff_t>(y / 2) * sv;
    int x0 = 0;
#ifdef SLIDELINK_YUV_AVX2
    if (avx2) x0 = rows_avx2(r0, r1, w, Y0, Y0 + sy, U, V);
#endif
    rows_scalar(r0, r1, x0, w, Y0, Y0 + sy, U, V);
  }
}

}  // namespace slidelink::render
