#pragma once
// Arguments of the drawing commands, shared by their command-line parsing in
// the executable (app/cmd_draw.cpp) and their implementation in the module
// (app/cmd_render.cpp).

#include <string>
#include <vector>

namespace slidelink::app {

struct RenderArgs {
  std::string case_path, mp4, png_dir, size = "1280x720", preset = "superfast";
  std::vector<std::string> sets;
  int fps = 30, crf = -1, qp = 21, bframes = 0;  // crf -1: constant quantizer qp
  double magnify = 0.0;
  bool no_overlay = false, no_trace = false, quiet = false;
};

struct SheetArgs {
  std::string case_path, png, tile = "400x225";
  std::vector<std::string> sets;
  int frames = 12, columns = 4, fps = 30;
  double magnify = 0.0;
};

struct PlotArgs {
  std::string png, size = "1000x620", title;
  std::string y = "tip_deflection";  // the quantity against time: one of the CSV's sample columns
};

struct FiguresArgs {
  std::string out = "out/figures", only, cases;  // cases: the case folder (default ./cases, else the source tree's)
  int jobs = 0;     // simulation threads; 0: one per core
  int modes = 16;   // the spectral reference's modes
  bool quiet = false;
};

}  // namespace slidelink::app
