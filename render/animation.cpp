#include "render/animation.hpp"

#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>

namespace slidelink::render {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Hands filled images to the writer thread and empty ones back: a fixed
// pool, so no frame buffer is allocated per frame.
class FrameQueue {
 public:
  explicit FrameQueue(int buffers) : pool_(static_cast<std::size_t>(buffers)) {
    for (auto& img : pool_) free_.push_back(&img);
  }
  Image* take_free() { return take_from(free_, false); }
  void push_full(Image* p) { put(full_, p); }
  Image* take_full() { return take_from(full_, true); }  // nullptr: no more frames
  void give_back(Image* p) { put(free_, p); }
  void close() {
    { std::lock_guard lk(mu_); done_ = true; }
    cv_.notify_all();
  }
  void fail() {
    { std::lock_guard lk(mu_); failed_ = true; }
    cv_.notify_all();
  }

 private:
  // Waits for a frame in q (or, if ends_when_done, the end of the stream);
  // nullptr once the stream failed or ended.
  Image* take_from(std::deque<Image*>& q, bool ends_when_done) {
    std::unique_lock lk(mu_);
    cv_.wait(lk, [&] { return !q.empty() || (ends_when_done && done_) || failed_; });
    if (failed_ || q.empty()) return nullptr;
    Image* p = q.front();
    q.pop_front();
    return p;
  }
  void put(std::deque<Image*>& q, Image* p) {
    { std::lock_guard lk(mu_); q.push_back(p); }
    cv_.notify_all();
  }

  std::vector<Image> pool_;  // the frame buffers
  std::deque<Image*> free_, full_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool done_ = false, failed_ = false;
};

}  // namespace

AnimationStats render_animation(const RunRecord& run, const AnimationOptions& opt, FrameSink& sink) {
  AnimationStats st;
  const auto t_start = Clock::now();
  FrameQueue q(3);
  std::exception_ptr writer_error;
  double write_ms = 0.0;
  // The writer opens the sink (an MP4's x264 encoder) while this thread
  // starts the canvas: they overlap (docs/log/rendering-passes.md, "Second pass", start-up).
  std::thread writer([&] {
    try {
      sink.open(opt.width, opt.height, opt.fps);
      while (Image* img = q.take_full()) {
        const auto t0 = Clock::now();
        sink.write(*img);
        write_ms += ms_since(t0);
        q.give_back(img);
      }
    } catch (...) {
      writer_error = std::current_exception();
      q.fail();
    }
  });

  long n = 0;
  double render_ms = 0.0;
  std::exception_ptr render_error;
  try {
    Canvas canvas(opt.width, opt.height, font_px_for(opt.height));
    SceneRenderer scene(run, opt.width, opt.height, opt.scene);
    st.magnify = scene.magnify();
    n = static_cast<long>(scene.frames());
    for (long k = 0; k < n; ++k) {
      Image* img = q.take_free();
      if (!img) break;  // the writer failed
      const auto t0 = Clock::now();
      scene.draw(canvas, static_cast<std::size_t>(k), *img);
      render_ms += ms_since(t0);
      q.push_full(img);
      if (opt.on_frame) opt.on_frame(k + 1, n);
    }
  } catch (...) {
    render_error = std::current_exception();
    q.fail();
  }
  q.close();
  writer.join();
  if (render_error) std::rethrow_exception(render_error);
  if (writer_error) std::rethrow_exception(writer_error);
  sink.finish();
  st.frames = n;
  st.wall_ms = ms_since(t_start) / std::max(1L, n);
  st.render_ms = render_ms / std::max(1L, n);
  st.write_ms = write_ms / std::max(1L, n);
  return st;
}

}  // namespace slidelink::render
