#pragma once
// A grid of N frames of one run in one image (quick visual checks, CI artifacts).

#include "render/image.hpp"
#include "render/run_record.hpp"
#include "render/scene.hpp"

namespace slidelink::render {

struct ContactSheetOptions {
  int frames = 12;                 // tiles, at evenly spaced times including both ends
  int columns = 4;
  int tile_width = 400, tile_height = 225;  // [px]
  double magnify = 0.0;            // 0 = automatic (same for every tile)
  int gap = 4;                     // [px] between tiles
  std::vector<double> times;       // tiles at these times (the nearest frames) instead of evenly spaced [s]
  bool status = false;             // tile labels give the free length and the transition element too
};

// Frame indices (into run.frames) the sheet shows, evenly spaced.
std::vector<std::size_t> contact_sheet_frames(std::size_t available, int tiles);

Image render_contact_sheet(const RunRecord& run, const ContactSheetOptions& opt);

}  // namespace slidelink::render
