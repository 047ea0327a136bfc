#pragma once
// Frames of a recorded run -> a FrameSink. Rendering (GL, this thread) and
// writing (encoder, a second thread) overlap through a small queue.

#include <functional>

#include "render/frame_sink.hpp"
#include "render/run_record.hpp"
#include "render/scene.hpp"

namespace slidelink::render {

struct AnimationOptions {
  int width = 1280, height = 720;  // [px]
  int fps = 30;
  SceneOptions scene;
  // Called after each frame with (frames drawn, frames in all): the caller's
  // progress line (app/progress.hpp). Empty: nothing.
  std::function<void(long done, long total)> on_frame;
};

struct AnimationStats {
  long frames = 0;
  double magnify = 1.0;
  double render_ms = 0.0;  // scene + overlay + readback, per frame [ms]
  double write_ms = 0.0;   // sink (conversion + encoding / PNG), per frame [ms]
  double wall_ms = 0.0;    // end to end, per frame [ms]
};

// Draws every frame of `run` and writes it; finish() is called on success.
// On any exception the sink is left unfinished (its destructor removes the output).
AnimationStats render_animation(const RunRecord& run, const AnimationOptions& opt, FrameSink& sink);

}  // namespace slidelink::render
