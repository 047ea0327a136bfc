#include "render/mp4_file.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>

namespace slidelink::render {

namespace {

// Big-endian box bytes; open()/close() patch each box's size in place.
class Boxes {
 public:
  void u8(unsigned v) { b_.push_back(static_cast<std::uint8_t>(v)); }
  void u16(unsigned v) { u8(v >> 8), u8(v); }
  void u32(std::uint32_t v) { u16(v >> 16), u16(v & 0xFFFF); }
  void u64(std::uint64_t v) { u32(static_cast<std::uint32_t>(v >> 32)), u32(static_cast<std::uint32_t>(v)); }
  void tag(const char* t) { b_.insert(b_.end(), t, t + 4); }
  void bytes(const std::uint8_t* p, std::size_t n) { b_.insert(b_.end(), p, p + n); }
  void zeros(std::size_t n) { b_.insert(b_.end(), n, 0); }
  void open(const char* t) {
    starts_.push_back(b_.size());
    u32(0), tag(t);
  }
  void full(const char* t, unsigned version, unsigned flags) {  // a "full box": version and flags
    open(t);
    u32(version << 24 | flags);
  }
  void close() {
    const std::size_t at = starts_.back();
    starts_.pop_back();
    const auto n = static_cast<std::uint32_t>(b_.size() - at);
    for (int i = 0; i < 4; ++i) b_[at + i] = static_cast<std::uint8_t>(n >> (24 - 8 * i));
  }
  void matrix() {  // unity, 16.16 and 2.30 fixed point
    for (std::uint32_t v : {0x00010000u, 0u, 0u, 0u, 0x00010000u, 0u, 0u, 0u, 0x40000000u}) u32(v);
  }
  std::vector<std::uint8_t>& data() { return b_; }

 private:
  std::vector<std::uint8_t> b_;
  std::vector<std::size_t> starts_;
};

std::uint32_t u32_or_throw(std::uint64_t v, const char* what) {
  if (v > std::numeric_limits<std::uint32_t>::max()) throw RenderError(std::string("MP4: ") + what + " too long");
  return static_cast<std::uint32_t>(v);
}

}  // namespace

Mp4File::Mp4File(int width, int height, int fps) : width_(width), height_(height), fps_(fps) {}

void Mp4File::set_parameter_sets(const std::uint8_t* sps, std::size_t sps_n, const std::uint8_t* pps, std::size_t pps_n) {
  if (sps_n < 4 || pps_n < 1 || sps_n > 0xFFFF || pps_n > 0xFFFF) throw RenderError("MP4: bad H.264 parameter sets");
  sps_.assign(sps, sps + sps_n);
  pps_.assign(pps, pps + pps_n);
}

void Mp4File::add_sample(const std::uint8_t* data, std::size_t n, std::int64_t pts, std::int64_t dts, bool key) {
  sizes_.push_back(u32_or_throw(n, "a frame"));
  mdat_.insert(mdat_.end(), data, data + n);
  pts_.push_back(pts);
  dts_.push_back(dts);
  if (key) keys_.push_back(static_cast<std::uint32_t>(sizes_.size()));
}

std::vector<std::uint8_t> Mp4File::header() const {
  if (sps_.empty()) throw RenderError("MP4: no parameter sets");
  const std::size_t n = sizes_.size();
  // Media time: 1000 ticks a frame; the movie's: milliseconds.
  const std::uint32_t tick = 1000, timescale = static_cast<std::uint32_t>(fps_) * tick;
  const std::int64_t dts0 = n ? dts_[0] : 0;
  std::int64_t first_shown = n ? pts_[0] : 0;
  bool reordered = false;  // B-frames: composition offsets and an edit list
  for (std::size_t k = 0; k < n; ++k) reordered = reordered || pts_[k] != dts_[k], first_shown = std::min(first_shown, pts_[k]);
  const std::uint32_t media_duration = u32_or_throw(std::uint64_t(n) * tick, "the video");
  const std::uint32_t movie_duration = u32_or_throw(std::uint64_t(n) * 1000 / fps_, "the video");
  const bool large = mdat_.size() > 0xFFFFFFFFull - 4096 - 16 * n;  // 64-bit mdat size and chunk offset

  Boxes b;
  b.open("ftyp");
  b.tag("isom"), b.u32(0x200);
  for (const char* t : {"isom", "iso2", "avc1", "mp41"}) b.tag(t);
  b.close();

  b.open("moov");
  b.full("mvhd", 0, 0);
  b.u32(0), b.u32(0), b.u32(1000), b.u32(movie_duration);
  b.u32(0x00010000), b.u16(0x0100), b.zeros(2 + 8);  // rate 1.0, volume 1.0
  b.matrix(), b.zeros(24), b.u32(2);                 // next track ID
  b.close();

  b.open("trak");
  b.full("tkhd", 0, 3);  // enabled, in the movie
  b.u32(0), b.u32(0), b.u32(1), b.u32(0), b.u32(movie_duration);
  b.zeros(8), b.u16(0), b.u16(0), b.u16(0), b.u16(0);  // layer, group, volume
  b.matrix(), b.u32(static_cast<std::uint32_t>(width_) << 16), b.u32(static_cast<std::uint32_t>(height_) << 16);
  b.close();
  if (reordered) {  // present from the first frame shown, not the first decoded
    b.open("edts");
    b.full("elst", 0, 0);
    b.u32(1), b.u32(movie_duration), b.u32(u32_or_throw(std::uint64_t(first_shown - dts0) * tick, "the delay")), b.u32(0x00010000);
    b.close();
    b.close();
  }
  b.open("mdia");
  b.full("mdhd", 0, 0);
  b.u32(0), b.u32(0), b.u32(timescale), b.u32(media_duration), b.u16(0x55C4), b.u16(0);  // "und"
  b.close();
  b.full("hdlr", 0, 0);
  b.u32(0), b.tag("vide"), b.zeros(12);
  const char name[] = "VideoHandler";
  b.bytes(reinterpret_cast<const std::uint8_t*>(name), sizeof name);
  b.close();
  b.open("minf");
  b.full("vmhd", 0, 1), b.zeros(8), b.close();
  b.open("dinf"), b.full("dref", 0, 0), b.u32(1), b.full("url ", 0, 1), b.close(), b.close(), b.close();
  b.open("stbl");

  b.full("stsd", 0, 0);
  b.u32(1);
  b.open("avc1");
  b.zeros(6), b.u16(1);  // data reference 1
  b.zeros(16), b.u16(static_cast<unsigned>(width_)), b.u16(static_cast<unsigned>(height_));
  b.u32(0x00480000), b.u32(0x00480000), b.u32(0), b.u16(1);  // 72 dpi, one frame a sample
  b.zeros(32), b.u16(0x18), b.u16(0xFFFF);                   // no compressor name, 24-bit colour
  b.open("avcC");
  b.u8(1), b.u8(sps_[1]), b.u8(sps_[2]), b.u8(sps_[3]);  // profile, constraints, level
  b.u8(0xFC | 3), b.u8(0xE0 | 1);                        // 4-byte NAL lengths, one SPS
  b.u16(static_cast<unsigned>(sps_.size())), b.bytes(sps_.data(), sps_.size());
  b.u8(1), b.u16(static_cast<unsigned>(pps_.size())), b.bytes(pps_.data(), pps_.size());
  if (sps_[1] == 100 || sps_[1] == 110 || sps_[1] == 122 || sps_[1] == 144)
    b.u8(0xFC | 1), b.u8(0xF8), b.u8(0xF8), b.u8(0);  // High profiles: 4:2:0, 8 bits, no SPS extension
  b.close();
  b.open("colr");
  b.tag("nclx"), b.u16(1), b.u16(1), b.u16(1), b.u8(0);  // BT.709 x3, limited range
  b.close();
  b.close();  // avc1
  b.close();  // stsd

  b.full("stts", 0, 0);  // decode-time deltas, run-length coded
  {
    std::vector<std::pair<std::uint32_t, std::uint32_t>> runs;
    for (std::size_t k = 0; k < n; ++k) {
      const std::int64_t d = k + 1 < n ? dts_[k + 1] - dts_[k] : 1;
      const std::uint32_t delta = u32_or_throw(static_cast<std::uint64_t>(std::max<std::int64_t>(d, 1)) * tick, "a frame");
      if (!runs.empty() && runs.back().second == delta) ++runs.back().first;
      else runs.emplace_back(1, delta);
    }
    b.u32(static_cast<std::uint32_t>(runs.size()));
    for (auto [count, delta] : runs) b.u32(count), b.u32(delta);
  }
  b.close();
  if (reordered) {
    b.full("ctts", 0, 0);  // composition offsets, run-length coded
    std::vector<std::pair<std::uint32_t, std::uint32_t>> runs;
    for (std::size_t k = 0; k < n; ++k) {
      const auto off = u32_or_throw(static_cast<std::uint64_t>(pts_[k] - dts_[k]) * tick, "a delay");
      if (!runs.empty() && runs.back().second == off) ++runs.back().first;
      else runs.emplace_back(1, off);
    }
    b.u32(static_cast<std::uint32_t>(runs.size()));
    for (auto [count, off] : runs) b.u32(count), b.u32(off);
    b.close();
  }
  b.full("stss", 0, 0);
  b.u32(static_cast<std::uint32_t>(keys_.size()));
  for (std::uint32_t k : keys_) b.u32(k);
  b.close();
  b.full("stsc", 0, 0);  // one chunk holds every sample
  b.u32(1), b.u32(1), b.u32(static_cast<std::uint32_t>(n)), b.u32(1);
  b.close();
  b.full("stsz", 0, 0);
  b.u32(0), b.u32(static_cast<std::uint32_t>(n));
  for (std::uint32_t s : sizes_) b.u32(s);
  b.close();
  // The chunk's offset: this box's own size is known, so is moov's.
  const std::size_t offset_at = b.data().size() + 16;
  b.full(large ? "co64" : "stco", 0, 0);
  b.u32(1);
  if (large) b.u64(0);
  else b.u32(0);
  b.close();
  b.close();  // stbl
  b.close();  // minf
  b.close();  // mdia
  b.close();  // trak
  b.close();  // moov

  const std::uint64_t payload = b.data().size() + (large ? 16 : 8);
  std::vector<std::uint8_t>& d = b.data();
  for (int i = 0, w = large ? 8 : 4; i < w; ++i) d[offset_at + i] = static_cast<std::uint8_t>(payload >> (8 * (w - 1 - i)));
  if (large) b.u32(1), b.tag("mdat"), b.u64(mdat_.size() + 16);
  else b.u32(static_cast<std::uint32_t>(mdat_.size() + 8)), b.tag("mdat");
  return std::move(d);
}

void Mp4File::write(std::FILE* f, const std::string& path) const {
  const std::vector<std::uint8_t> head = header();
  if (std::fwrite(head.data(), 1, head.size(), f) != head.size() ||
      std::fwrite(mdat_.data(), 1, mdat_.size(), f) != mdat_.size() || std::fflush(f) != 0)
    throw RenderError("MP4: cannot write " + path + ": " + std::strerror(errno));
}

}  // namespace slidelink::render
