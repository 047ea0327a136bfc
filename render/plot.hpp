#pragma once
// Figures like the paper's: time on x, tip deflection in mm on y, ticks,
// labels, a legend and a title, drawn with the same offscreen stack.

#include <cmath>
#include <string>
#include <vector>

#include "render/canvas.hpp"
#include "render/image.hpp"

namespace slidelink::render {

struct PlotSeries {
  std::string label;
  std::vector<double> x;  // time [s]
  std::vector<double> y;  // tip deflection [mm]
  Rgba colour{0, 0, 0, 0};  // alpha 0: series_colour(index)
  float width = 0.0f;       // line width [px]; 0: the default for the font size
  bool line = true;         // false: markers only (plot-sweep's failed runs), whatever PlotOptions::markers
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
  float legend_left = 0, legend_top = 0, legend_right = 0, legend_bottom = 0;  // the legend's box [px]
  float px(double x) const { return left + static_cast<float>(frac(x, x0, x1, log_x)) * (right - left); }
  float py(double y) const { return bottom - static_cast<float>(frac(y, y0, y1, log_y)) * (bottom - top); }
  static double frac(double v, double a, double b, bool lg) {
    return lg ? std::log10(v / a) / std::log10(b / a) : (v - a) / (b - a);
  }
};

// Series colours, in order (cycled).
Rgba series_colour(std::size_t i);
// What series i is drawn in: its own colour, or series_colour(i).
Rgba plot_colour(const PlotSeries& s, std::size_t i);
// The line width series s is drawn with at body font size fs. [px]
float plot_line_width(const PlotSeries& s, float fs);
// Body font size of a plot `height` pixels high. [px]
float plot_font_px(int height);

// Ticks at 1-2-5 steps covering [lo, hi] with about `target` intervals.
std::vector<double> nice_ticks(double lo, double hi, int target);
// Ticks at powers of ten within [lo, hi] (lo > 0), every k-th decade so that
// there are at most `target` of them.
std::vector<double> decade_ticks(double lo, double hi, int target);

// Renders the plot into `out` (width x height). Throws RenderError.
PlotAxes render_plot(const std::vector<PlotSeries>& series, const PlotOptions& opt, Image& out);
// The same on a canvas made once for many plots of one size (a canvas costs a
// GL context and a font atlas): Canvas(opt.width, opt.height, plot_font_px(opt.height)).
PlotAxes render_plot(const std::vector<PlotSeries>& series, const PlotOptions& opt, Canvas& canvas, Image& out);

}  // namespace slidelink::render
