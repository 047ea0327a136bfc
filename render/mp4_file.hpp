#pragma once
// One H.264 video track in an MP4 file (ISO/IEC 14496-12, the avcC of
// 14496-15), the index (moov) before the samples (mdat) so that a browser
// plays it while it downloads ("faststart"). The MP4 writer uses this instead
// of libavformat: libavformat and the libavcodec it needs map about 110
// libraries, 62-86 ms of dynamic loading that holds the loader's lock the
// renderer's LLVM compiles wait on (docs/log/rendering-passes.md, "Third pass").
// Tested by decoding with libavformat + libavcodec (tests/render/test_writers.cpp).

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "render/image.hpp"

namespace slidelink::render {

class Mp4File {
 public:
  // Colour tags (the colr box): BT.709 primaries, transfer and matrix, limited range.
  Mp4File(int width, int height, int fps);
  // The parameter sets, each one NAL unit without its length or start code.
  void set_parameter_sets(const std::uint8_t* sps, std::size_t sps_n, const std::uint8_t* pps, std::size_t pps_n);
  // One access unit in decode order: NAL units each after a 4-byte big-endian
  // length. pts and dts count frames (1/fps); dts never exceeds pts.
  void add_sample(const std::uint8_t* data, std::size_t n, std::int64_t pts, std::int64_t dts, bool key);
  long samples() const { return static_cast<long>(sizes_.size()); }
  // ftyp, moov, mdat into f (the caller's temporary file, which it then
  // closes); RenderError naming path on failure.
  void write(std::FILE* f, const std::string& path) const;
  // The same bytes in memory (tests).
  std::vector<std::uint8_t> header() const;  // ftyp + moov + mdat's box header

 private:
  int width_, height_, fps_;
  std::vector<std::uint8_t> sps_, pps_;
  ByteBuffer mdat_;                  // the samples, back to back [bytes]
  std::vector<std::uint32_t> sizes_;  // per sample [bytes]
  std::vector<std::int64_t> pts_, dts_;  // per sample [frames]
  std::vector<std::uint32_t> keys_;   // 1-based numbers of the sync samples
};

}  // namespace slidelink::render
