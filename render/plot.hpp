#pragma once
// Figures like the paper's: time on x, tip deflection in mm on y, ticks,
// labels, a legend and a title, drawn with the same offscreen stack.

#include <string>
#include <vector>

#include "render/image.hpp"

namespace slidelink::render {

struct PlotSeries {
  std::string label;
  std::vector<double> x;  // time [s]
  std::vector<double> y;  // tip deflection [mm]
};

struct PlotOptions {
  int width = 1000, height = 620;  // [px]
  std::string title;
  std::string x_label = "time t [s]";
  std::string y_label = "tip deflection [mm]";
};

// Data -> pixel mapping of a drawn plot (tests check curves against it).
struct PlotAxes {
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;      // data range shown
  float left = 0, right = 1, top = 0, bottom = 1;  // plot area [px]
  float px(double x) const { return left + static_cast<float>((x - x0) / (x1 - x0)) * (right - left); }
  float py(double y) const { return bottom - static_cast<float>((y - y0) / (y1 - y0)) * (bottom - top); }
};

// Series colours, in order (cycled).
Rgba series_colour(std::size_t i);

// Ticks at 1-2-5 steps covering [lo, hi] with about `target` intervals.
std::vector<double> nice_ticks(double lo, double hi, int target);

// Renders the plot into `out` (width x height). Throws RenderError.
PlotAxes render_plot(const std::vector<PlotSeries>& series, const PlotOptions& opt, Image& out);

}  // namespace slidelink::render
