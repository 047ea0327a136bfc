#pragma once
// One served case: the live scene with its Dear ImGui controls, rendered
// offscreen on its own thread whenever something changes (input, playback a
// viewer waits for, a finished rerun, a recording's progress), reruns in a
// background thread, and recordings under the output directory.
//
// Threads: the HTTP handlers call the public functions; the render thread
// owns every GL and ImGui context (ImGui's current context is a process
// global, so no other thread draws); the run thread simulates.

#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "serve/codec.hpp"
#include "serve/input.hpp"

namespace slidelink {
struct Model;
}

namespace slidelink::serve {

struct SessionOptions {
  std::string out_dir = "out/serve";  // recordings
  FrameCodec codec = FrameCodec::jpeg;
  int jpeg_quality = 85;
  bool deltas = true;         // changed tiles to a page that asks for them (codec.hpp); else whole frames
  int record_fps = 30;        // MP4 recordings
  double max_fps = 60.0;      // playback frames per second, at most
  double max_run_bytes = 64e6;   // a run needing more (frames, CSV, recording) is refused with a message
};

// One picture as published to the page: whole (compressed by the codec, on
// first demand) or as its changed tiles from the frame before (`base`).
struct Frame {
  std::uint64_t seq = 0;    // 1, 2, ... in publication order
  std::uint64_t input = 0;  // the page's last event drawn into it
  std::shared_ptr<const render::Image> pixels;
  std::uint64_t base = 0;   // the frame `delta` changes into this one (0: none)
  std::string delta;        // encode_tiles() from base
  mutable std::once_flag whole_once;
  mutable std::string whole;  // the codec's image, once a page asked for it whole
  const char* mime = "image/jpeg";  // whole's
  int width = 0, height = 0;
  double t = 0.0;           // simulated time shown [s]
  std::uint64_t run = 0;    // the run shown (0: none yet)
  int records = 0;          // recordings finished so far
  std::string cursor = "default";  // the CSS cursor ImGui asks for
  double render_ms = 0.0, encode_ms = 0.0;  // its cost on the render thread (wall)
  // Where its input's latency went (system clock, us since the epoch, as the
  // page's performance.timeOrigin): the input's batch taken by the server, the
  // render thread awake for it, rasterised, encoded (docs/serve.md). 0: none.
  std::int64_t recv_us = 0, wake_us = 0, drawn_us = 0, encoded_us = 0;
};

// What a frame request is answered with.
struct FrameBody {
  const std::string* bytes = nullptr;
  const char* mime = "";
  bool deflated = false;  // Content-Encoding: deflate
};

struct FrameWait {
  std::shared_ptr<const Frame> frame;  // a frame newer than asked for, or null
  std::uint64_t input = 0;             // the page's last event taken, drawn or not
};

struct Counters {
  std::uint64_t renders = 0;       // frames rasterised (GL + readback)
  std::uint64_t imgui_frames = 0;  // ImGui frames, rasterised or not (input steps)
  std::uint64_t encodes = 0;       // frames compressed and published
  std::uint64_t runs = 0;          // reruns finished (including failed ones)
};

// A finished recording's file, for a download.
struct Download {
  std::string path, filename, mime;
};

// About what one run of `m` holds in a session (its frames, CSV, charts and
// a recording's frames). [bytes]
double run_bytes(const Model& m, int record_fps);

class Session {
 public:
  // `case_json` must load (the caller checked it); `name` is its default name.
  Session(nlohmann::json case_json, std::string name, SessionOptions opt);
  ~Session();  // stops the threads; an unfinished recording leaves no file
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  void push(InputBatch batch);
  // Waits up to `timeout` for a frame newer than `after_frame` (drawing one
  // if something changed), or for input newer than `after_input` that
  // changed nothing on screen.
  // Of the page's view `view` (its own size and frames; "" for a client that names none).
  FrameWait wait_frame(const std::string& view, std::uint64_t after_frame, std::uint64_t after_input,
                       std::chrono::milliseconds timeout);
  // `f` for a page that has frame `have` on screen: its tiles from there
  // when the page takes tiles and has the frame they change, else whole.
  FrameBody body(const Frame& f, std::uint64_t have, bool tiles);
  nlohmann::json status(const std::string& view = "") const;  // the shared state and that view's
  void rerun();   // reruns the case as edited
  void record();  // records the run shown (nothing without one, or while one records)
  void cancel();  // stops the rerun under way (the run shown stays)
  std::optional<Download> download(int id, const std::string& kind) const;
  Counters counters() const;
  void stop();    // idempotent; wakes every waiter

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace slidelink::serve
