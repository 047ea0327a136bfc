#include "render/run_record.hpp"

#include <cmath>

#include "core/simulate.hpp"

namespace slidelink::render {

RunRecord record_run(const Model& m, double interval, const std::function<void(std::size_t frames)>& on_frame,
                     const Observer& also) {
  RunRecord r{m, interval, {}, true, {}};
  r.frames.reserve(static_cast<std::size_t>(std::floor(m.duration / interval)) + 2);
  const RunResult res = simulate(m, interval, [&](const Sample& s) {
    r.frames.push_back(FrameState{s.t, *s.kin, *s.mesh, *s.q, s.joints});
    if (on_frame) on_frame(r.frames.size());
    if (also) also(s);
  });
  r.ok = res.ok;
  r.failure = res.failure;
  return r;
}

}  // namespace slidelink::render
