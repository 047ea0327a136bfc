#pragma once
// Pictures of the paper's mechanism figures (Figs. 2, 9, 12), drawn by the
// scene renderer on a canvas made once for all of them (app/cmd_figures.cpp).

#include <string>

#include "render/canvas.hpp"
#include "render/image.hpp"
#include "render/run_record.hpp"

namespace slidelink::render {

// Frame k of the run with its parts named: base joint, shoulder, revolute
// joint, hub, flexible link (and end mass), and the global axes at the base.
Image render_mechanism(const RunRecord& run, std::size_t k, Canvas& canvas, const std::string& title,
                       const std::string& subtitle);

// The last frame, the first one faint under it, and the tip's path between;
// the tips labelled `start` and `end`.
Image render_configuration(const RunRecord& run, Canvas& canvas, const std::string& title, const std::string& subtitle,
                           const std::string& start, const std::string& end);

}  // namespace slidelink::render
