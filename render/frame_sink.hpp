#pragma once
// Where rendered frames go. The renderer only knows this interface, so the
// encoders (libpng, libdeflate, libx264) stay behind it.

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "render/image.hpp"

namespace slidelink::render {

class FrameSink {
 public:
  virtual ~FrameSink() = default;  // without finish(): any partial output is removed
  // Called once before the first frame.
  virtual void open(int width, int height, int fps) = 0;
  virtual void write(const Image& frame) = 0;
  // Flushes and makes the output appear under its final name.
  virtual void finish() = 0;
};

// Discards frames (benchmarks, dry runs).
class NullSink final : public FrameSink {
 public:
  void open(int, int, int) override {}
  void write(const Image&) override { ++frames_; }
  void finish() override {}
  long frames() const { return frames_; }

 private:
  long frames_ = 0;
};

// DIR/frame_000000.png ...; each file appears complete (temp + rename). The
// directory is created if missing. On failure the frames written so far are
// removed. Frames are compressed on `threads` workers (0: one per core, at
// most 4) while the caller draws the next ones; write() only copies the rows.
class PngSequenceSink final : public FrameSink {
 public:
  explicit PngSequenceSink(std::string dir, int threads = 0);
  ~PngSequenceSink() override;
  void open(int width, int height, int fps) override;
  void write(const Image& frame) override;
  void finish() override;
  static std::string frame_name(long index);  // "frame_000042.png"

 private:
  struct Pool;
  void stop();  // ends the workers (after the queued frames unless one failed)
  std::string dir_;
  int threads_;
  std::unique_ptr<Pool> pool_;
  long next_ = 0;
  bool finished_ = false;
};

// Sends every frame to all of its sinks (MP4 and PNG frames in one run).
class TeeSink final : public FrameSink {
 public:
  void add(std::unique_ptr<FrameSink> s) { sinks_.push_back(std::move(s)); }
  bool empty() const { return sinks_.empty(); }
  void open(int w, int h, int fps) override {
    for (auto& s : sinks_) s->open(w, h, fps);
  }
  void write(const Image& f) override {
    for (auto& s : sinks_) s->write(f);
  }
  void finish() override {
    for (auto& s : sinks_) s->finish();
  }

 private:
  std::vector<std::unique_ptr<FrameSink>> sinks_;
};

struct Mp4Options {
  std::string preset = "superfast";  // x264 speed preset (docs/performance-notes.md)
  // Rate control: a constant quantizer unless crf >= 0. At equal size it
  // measured higher PSNR than crf 20 and, with weighted prediction,
  // scene-cut detection and deblocking off, 0.63-0.65 of x264's time: no
  // half-size picture at all (docs/log/rendering-passes.md, "Third pass").
  int crf = -1;                     // x264 constant rate factor (lower = better), -1: use qp
  int qp = 21;                      // x264 constant quantizer of P pictures (I: about qp - 3)
  int threads = 0;                  // x264 threads, 0 = automatic
  // B-frames, -1: the preset's (superfast: 3). None by default: x264
  // superfast took 20-30% less time per frame for files 1.6-2.9% larger
  // (docs/log/rendering-passes.md, "Second pass", B-frames).
  int bframes = 0;
};

// H.264 from libx264 in an MP4 (render/mp4_file): yuv420p, BT.709 limited
// range tagged to match the RGB->YUV conversion, moov before mdat. Loads
// libx264 (once per process, about 1 ms) and throws RenderError here when it
// is missing, before a long simulation; open() throws on refused settings.
std::unique_ptr<FrameSink> make_mp4_sink(const std::string& path, const Mp4Options& opt = {});
// With extra libx264 options, "key=value:key=value" (render_bench's experiments).
std::unique_ptr<FrameSink> make_mp4_sink(const std::string& path, const Mp4Options& opt, const std::string& x264_params);
// Such a string as (key, value) pairs in order; a bare key is "key=1".
std::vector<std::pair<std::string, std::string>> x264_param_pairs(const std::string& params);

}  // namespace slidelink::render
