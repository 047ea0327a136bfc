#pragma once
// Figures like the paper's: time on x, tip deflection in mm on y, ticks,
// labels, a legend and a title, drawn with the same offscreen stack.

#include <cmath>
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
  bool log_x = false, log_y = false;  // decade axes (non-positive data is skipped)
  bool markers = false;               // a dot at every data point as well as the line
};

// Data -> pixel mapping of a drawn plot (tests check curves against it).
struct PlotAxes {
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;      // data range shown (data units, also on log axes)
  float left = 0, right = 1, top = 0, bottom = 1;  // plot area [px]
  bool log_x = false, log_y = false;          // decade axes: positions by log10
  float px(double x) const { return left + static_cast<float>(frac(x, x0, x1, log_x)) * (right - left); }
  float py(double y) const { return bottom - static_cast<float>(frac(y, y0, y1, log_y)) * (bottom - top); }
  static double frac(double v, double a, double b, bool lg) {
    return lg ? std::log10(v / a) / std::log10(b / a) : (v - a) / (b - a);
  }
};

// Series colours, in order (cycled).
Rgba series_colour(std::size_t i);

// Ticks at 1-2-5 steps covering [lo, hi] with about `target` intervals.
std::vector<double> nice_ticks(double lo, double hi, int target);
// Ticks at powers of ten within [lo, hi] (lo > 0), every k-th decade so that
// there are at most `target` of them.
std::vector<double> decade_ticks(double lo, double hi, int target);

// Renders the plot into `out` (width x height). Throws RenderError.
PlotAxes render_plot(const std::vector<PlotSeries>& series, const PlotOptions& opt, Image& out);

}  // namespace slidelink::render
