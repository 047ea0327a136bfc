#include "render/contact_sheet.hpp"

#include <algorithm>
#include <cmath>

namespace slidelink::render {

std::vector<std::size_t> contact_sheet_frames(std::size_t available, int tiles) {
  std::vector<std::size_t> idx;
  if (available == 0 || tiles <= 0) return idx;
  const std::size_t n = std::min<std::size_t>(available, static_cast<std::size_t>(tiles));
  for (std::size_t i = 0; i < n; ++i)
    idx.push_back(n == 1 ? 0 : static_cast<std::size_t>(std::llround(static_cast<double>(i) * (available - 1) / (n - 1))));
  return idx;
}

Image render_contact_sheet(const RunRecord& run, const ContactSheetOptions& opt) {
  if (opt.frames <= 0 || opt.columns <= 0) throw RenderError("contact sheet: frames and columns must be positive");
  std::vector<std::size_t> idx;
  if (opt.times.empty()) {
    idx = contact_sheet_frames(run.frames.size(), opt.frames);
  } else if (!run.frames.empty()) {
    for (double t : opt.times) {
      const double k = std::round((t - run.frames.front().t) / std::max(run.interval, 1e-300));
      idx.push_back(static_cast<std::size_t>(std::clamp(k, 0.0, static_cast<double>(run.frames.size() - 1))));
    }
  }
  if (idx.empty()) throw RenderError("contact sheet: the run has no frames");
  const int cols = std::min<int>(opt.columns, static_cast<int>(idx.size()));
  const int rows = (static_cast<int>(idx.size()) + cols - 1) / cols;
  const int g = std::max(0, opt.gap);
  Image sheet(cols * opt.tile_width + (cols + 1) * g, rows * opt.tile_height + (rows + 1) * g);
  for (std::size_t p = 0; p < sheet.rgba.size(); p += 4)
    sheet.rgba[p] = 60, sheet.rgba[p + 1] = 64, sheet.rgba[p + 2] = 72, sheet.rgba[p + 3] = 255;

  SceneOptions so;
  so.magnify = opt.magnify;
  so.overlay = false;
  so.tile_label = true;
  so.tile_status = opt.status;
  Canvas canvas(opt.tile_width, opt.tile_height, font_px_for(opt.tile_height) * 1.4f);
  const SceneRenderer scene(run, opt.tile_width, opt.tile_height, so);
  Image tile;
  for (std::size_t i = 0; i < idx.size(); ++i) {
    scene.draw(canvas, idx[i], tile);
    const int c = static_cast<int>(i) % cols, r = static_cast<int>(i) / cols;
    sheet.blit(tile, g + c * (opt.tile_width + g), g + r * (opt.tile_height + g));
  }
  return sheet;
}

}  // namespace slidelink::render
