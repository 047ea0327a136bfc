#include "render/plot.hpp"

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "render/canvas.hpp"
#include "render/im_colour.hpp"

namespace slidelink::render {

namespace {

// Tableau-like, readable on white, distinguishable in print.
constexpr Rgba kSeries[] = {{31, 119, 180, 255}, {214, 39, 40, 255},  {44, 160, 44, 255},
                            {255, 127, 14, 255}, {148, 103, 189, 255}, {140, 86, 75, 255},
                            {227, 119, 194, 255}, {23, 190, 207, 255}};


double step_for(double span, int target) {
  const double raw = span / std::max(1, target);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double f : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (f * p >= raw) return f * p;
  return 10.0 * p;
}

std::string tick_label(double v, double step) {
  const int dec = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", dec + (std::fmod(step * std::pow(10, dec), 1.0) > 1e-6 ? 1 : 0), v);
  if (std::string(buf).find_first_not_of("-0.") == std::string::npos) return "0";
  return buf;
}

}  // namespace

Rgba series_colour(std::size_t i) { return kSeries[i % (sizeof kSeries / sizeof kSeries[0])]; }
Rgba plot_colour(const PlotSeries& s, std::size_t i) { return s.colour.a ? s.colour : series_colour(i); }
float plot_line_width(const PlotSeries& s, float fs) { return s.width > 0 ? s.width : std::max(1.5f, 0.12f * fs); }
float plot_font_px(int height) { return std::clamp(static_cast<float>(height) * 0.027f, 10.0f, 24.0f); }

std::vector<double> decade_ticks(double lo, double hi, int target) {
  std::vector<double> t;
  if (!(lo > 0.0) || !(hi >= lo)) return t;
  const int e0 = static_cast<int>(std::ceil(std::log10(lo) - 1e-9)), e1 = static_cast<int>(std::floor(std::log10(hi) + 1e-9));
  const int every = std::max(1, (e1 - e0 + target) / std::max(1, target));
  for (int e = e0; e <= e1; ++e)
    if ((e - e0) % every == 0) t.push_back(std::pow(10.0, e));
  return t;
}

namespace {
std::string decade_label(double v) {
  const int e = static_cast<int>(std::lround(std::log10(v)));
  if (e == 0) return "1";
  if (e == 1) return "10";
  char buf[16];
  std::snprintf(buf, sizeof buf, "1e%d", e);
  return buf;
}
}  // namespace

std::vector<double> nice_ticks(double lo, double hi, int target) {
  std::vector<double> t;
  if (!(hi > lo)) return {lo};
  const double step = step_for(hi - lo, target);
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step; v += step)
    t.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  return t;
}

namespace {

// A point is drawn when finite and, on a log axis, positive.
bool shown(const PlotOptions& opt, double x, double y) {
  return std::isfinite(x) && std::isfinite(y) && (!opt.log_x || x > 0.0) && (!opt.log_y || y > 0.0);
}

// Log axes: snapped outwards to whole decades.
void snap_to_decades(double& lo, double& hi) {
  lo = std::pow(10.0, std::floor(std::log10(lo) + 1e-9));
  hi = std::pow(10.0, std::ceil(std::log10(hi) - 1e-9));
  if (hi <= lo) hi = lo * 10.0;
}

struct Range {
  double xl = 1e300, xh = -1e300, yl = 1e300, yh = -1e300;
  double ystep = 1.0;  // y tick spacing (linear y)
};

// The axes' extent: the shown data, y padded and snapped outwards to ticks;
// x stays on the data (time starts at 0).
Range data_range(const std::vector<PlotSeries>& series, const PlotOptions& opt) {
  Range r;
  for (const auto& s : series) {
    if (s.x.size() != s.y.size()) throw RenderError("plot: series '" + s.label + "' x/y sizes differ");
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!shown(opt, s.x[i], s.y[i])) continue;
      r.xl = std::min(r.xl, s.x[i]), r.xh = std::max(r.xh, s.x[i]);
      r.yl = std::min(r.yl, s.y[i]), r.yh = std::max(r.yh, s.y[i]);
    }
  }
  if (r.xl > r.xh) throw RenderError("plot: no finite data");
  if (opt.log_x) {
    snap_to_decades(r.xl, r.xh);
  } else if (r.xh - r.xl < 1e-12) {
    r.xh = r.xl + 1.0;
  }
  if (opt.log_y) {
    snap_to_decades(r.yl, r.yh);
  } else {
    if (r.yh - r.yl < 1e-12) r.yl -= 1.0, r.yh += 1.0;
    const double ypad = 0.06 * (r.yh - r.yl);
    r.yl -= ypad, r.yh += ypad;
    const std::vector<double> yt0 = nice_ticks(r.yl, r.yh, 6);
    r.ystep = yt0.size() > 1 ? yt0[1] - yt0[0] : 1.0;
    r.yl = std::floor(r.yl / r.ystep + 1e-9) * r.ystep;
    r.yh = std::ceil(r.yh / r.ystep - 1e-9) * r.ystep;
  }
  return r;
}

// Ticks and their labels along both axes.
struct Ticks {
  std::vector<double> x, y;
  std::vector<std::string> x_label, y_label;
};
Ticks ticks_for(const Range& r, const PlotOptions& opt) {
  Ticks t;
  t.x = opt.log_x ? decade_ticks(r.xl, r.xh, 10) : nice_ticks(r.xl, r.xh, 8);
  t.y = opt.log_y ? decade_ticks(r.yl, r.yh, 8) : nice_ticks(r.yl, r.yh, 6);
  const double xstep = t.x.size() > 1 ? t.x[1] - t.x[0] : 1.0;
  for (double v : t.x) t.x_label.push_back(opt.log_x ? decade_label(v) : tick_label(v, xstep));
  for (double v : t.y) t.y_label.push_back(opt.log_y ? decade_label(v) : tick_label(v, r.ystep));
  return t;
}

// The plot area inside the margins that the labels need.
PlotAxes layout(const Range& r, const Ticks& t, const PlotOptions& opt, ImFont* font, float fs) {
  float ylab_w = 0;
  for (const std::string& lab : t.y_label) ylab_w = std::max(ylab_w, font->CalcTextSizeA(fs, 1e9f, 0, lab.c_str()).x);
  PlotAxes ax;
  ax.x0 = r.xl, ax.x1 = r.xh, ax.y0 = r.yl, ax.y1 = r.yh;
  ax.log_x = opt.log_x, ax.log_y = opt.log_y;
  ax.left = 1.6f * fs + ylab_w + 0.8f * fs;
  ax.right = static_cast<float>(opt.width) - 1.2f * fs;
  ax.top = (opt.title.empty() ? 1.0f : 2.4f) * fs;
  ax.bottom = static_cast<float>(opt.height) - 3.0f * fs;
  if (ax.right - ax.left < 20 || ax.bottom - ax.top < 20) throw RenderError("plot: image too small");
  return ax;
}

constexpr ImU32 kInk = IM_COL32(20, 20, 20, 255);

void draw_grid(ImDrawList* dl, const PlotAxes& ax, const Ticks& t, const PlotOptions& opt) {
  const ImU32 grid = IM_COL32(225, 225, 225, 255);
  for (double v : t.x) dl->AddLine(ImVec2(ax.px(v), ax.top), ImVec2(ax.px(v), ax.bottom), grid, 1.0f);
  for (double v : t.y) dl->AddLine(ImVec2(ax.left, ax.py(v)), ImVec2(ax.right, ax.py(v)), grid, 1.0f);
  if (!opt.log_y && ax.y0 < 0 && ax.y1 > 0)
    dl->AddLine(ImVec2(ax.left, ax.py(0)), ImVec2(ax.right, ax.py(0)), IM_COL32(170, 170, 170, 255), 1.0f);
}

// Curves (and markers), clipped to the plot area.
void draw_curves(ImDrawList* dl, const PlotAxes& ax, const std::vector<PlotSeries>& series, const PlotOptions& opt,
                 float fs) {
  dl->PushClipRect(ImVec2(ax.left, ax.top), ImVec2(ax.right, ax.bottom), true);
  std::vector<ImVec2> pts;
  for (std::size_t i = 0; i < series.size(); ++i) {
    pts.clear();
    const auto& s = series[i];
    for (std::size_t j = 0; j < s.x.size(); ++j) {
      if (!shown(opt, s.x[j], s.y[j])) continue;
      pts.emplace_back(ax.px(s.x[j]), ax.py(s.y[j]));
    }
    if (pts.size() >= 2 && s.line)
      dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), im_col(plot_colour(s, i)), 0, plot_line_width(s, fs));
    if (opt.markers || !s.line)
      for (const ImVec2& p : pts) dl->AddCircleFilled(p, std::max(2.5f, 0.22f * fs), im_col(plot_colour(s, i)));
  }
  dl->PopClipRect();
}

// Axes box, ticks and tick labels.
void draw_ticks(ImDrawList* dl, const PlotAxes& ax, const Ticks& t, ImFont* font, float fs) {
  dl->AddRect(ImVec2(ax.left, ax.top), ImVec2(ax.right, ax.bottom), kInk, 0.0f, 0, 1.2f);
  const float tick = 0.35f * fs;
  for (std::size_t k = 0; k < t.x.size(); ++k) {
    const float x = ax.px(t.x[k]);
    dl->AddLine(ImVec2(x, ax.bottom), ImVec2(x, ax.bottom - tick), kInk, 1.2f);
    const char* lab = t.x_label[k].c_str();
    const ImVec2 sz = font->CalcTextSizeA(fs, 1e9f, 0, lab);
    dl->AddText(font, fs, ImVec2(x - 0.5f * sz.x, ax.bottom + 0.25f * fs), kInk, lab);
  }
  for (std::size_t k = 0; k < t.y.size(); ++k) {
    const float y = ax.py(t.y[k]);
    dl->AddLine(ImVec2(ax.left, y), ImVec2(ax.left + tick, y), kInk, 1.2f);
    const char* lab = t.y_label[k].c_str();
    const ImVec2 sz = font->CalcTextSizeA(fs, 1e9f, 0, lab);
    dl->AddText(font, fs, ImVec2(ax.left - 0.3f * fs - sz.x, y - 0.5f * sz.y), kInk, lab);
  }
}

// Axis titles and the plot title.
void draw_titles(ImDrawList* dl, const PlotAxes& ax, const PlotOptions& opt, ImFont* font, ImFont* tfont, float fs) {
  {
    const ImVec2 sz = font->CalcTextSizeA(fs, 1e9f, 0, opt.x_label.c_str());
    dl->AddText(font, fs, ImVec2(0.5f * (ax.left + ax.right - sz.x), ax.bottom + 1.5f * fs), kInk, opt.x_label.c_str());
  }
  {
    // Rotated y label: laid out mid-image (glyphs outside the clip rect
    // would be dropped), then its vertices turned by -90 degrees onto the left margin.
    const ImVec2 sz = font->CalcTextSizeA(fs, 1e9f, 0, opt.y_label.c_str());
    const int v0 = dl->VtxBuffer.Size;
    const ImVec2 mid(0.5f * static_cast<float>(opt.width), 0.5f * static_cast<float>(opt.height));
    const ImVec2 c(0.4f * fs + 0.5f * sz.y, 0.5f * (ax.top + ax.bottom));
    dl->AddText(font, fs, ImVec2(mid.x - 0.5f * sz.x, mid.y - 0.5f * sz.y), kInk, opt.y_label.c_str());
    for (int i = v0; i < dl->VtxBuffer.Size; ++i) {
      ImVec2& p = dl->VtxBuffer[i].pos;
      const float dx = p.x - mid.x, dy = p.y - mid.y;
      p = ImVec2(c.x + dy, c.y - dx);
    }
  }
  if (!opt.title.empty()) {
    const ImVec2 sz = tfont->CalcTextSizeA(tfont->FontSize, 1e9f, 0, opt.title.c_str());
    dl->AddText(tfont, tfont->FontSize, ImVec2(0.5f * (ax.left + ax.right - sz.x), 0.5f * fs), kInk, opt.title.c_str());
  }
}

// Legend, top right inside the axes; its box goes into ax.
void draw_legend(ImDrawList* dl, PlotAxes& ax, const std::vector<PlotSeries>& series, ImFont* font, float fs) {
  float lw = 0;
  for (const auto& s : series) lw = std::max(lw, font->CalcTextSizeA(fs, 1e9f, 0, s.label.c_str()).x);
  const float line = 2.0f * fs, pad = 0.5f * fs, row = 1.3f * fs;
  const ImVec2 p1(ax.right - 0.6f * fs, ax.top + 0.6f * fs);
  const ImVec2 p0(p1.x - (lw + line + 3 * pad), p1.y);
  const ImVec2 p2(p1.x, p1.y + row * static_cast<float>(series.size()) + pad);
  ax.legend_left = p0.x, ax.legend_top = p0.y, ax.legend_right = p2.x, ax.legend_bottom = p2.y;
  dl->AddRectFilled(p0, p2, IM_COL32(255, 255, 255, 230));
  dl->AddRect(p0, p2, IM_COL32(160, 160, 160, 255));
  for (std::size_t i = 0; i < series.size(); ++i) {
    const float y = p0.y + pad + row * (static_cast<float>(i) + 0.5f) - 0.1f * fs;
    if (series[i].line)
      dl->AddLine(ImVec2(p0.x + pad, y), ImVec2(p0.x + pad + line, y), im_col(plot_colour(series[i], i)),
                  std::min(plot_line_width(series[i], fs), 0.5f * fs));
    else
      dl->AddCircleFilled(ImVec2(p0.x + pad + 0.5f * line, y), std::max(2.5f, 0.22f * fs), im_col(plot_colour(series[i], i)));
    dl->AddText(font, fs, ImVec2(p0.x + 2 * pad + line, y - 0.55f * fs), kInk, series[i].label.c_str());
  }
}

}  // namespace

PlotAxes render_plot(const std::vector<PlotSeries>& series, const PlotOptions& opt, Image& out) {
  Canvas canvas(opt.width, opt.height, plot_font_px(opt.height));
  return render_plot(series, opt, canvas, out);
}

PlotAxes render_plot(const std::vector<PlotSeries>& series, const PlotOptions& opt, Canvas& canvas, Image& out) {
  if (series.empty()) throw RenderError("plot: no series");
  if (canvas.width() != opt.width || canvas.height() != opt.height)
    throw RenderError("plot: the canvas is not the plot's size");
  const Range r = data_range(series, opt);
  const float fs = canvas.font_px();
  ImDrawList* dl = canvas.begin(Rgba{255, 255, 255, 255});
  const Ticks t = ticks_for(r, opt);
  PlotAxes ax = layout(r, t, opt, canvas.body_font(), fs);
  draw_grid(dl, ax, t, opt);
  draw_curves(dl, ax, series, opt, fs);
  draw_ticks(dl, ax, t, canvas.body_font(), fs);
  draw_titles(dl, ax, opt, canvas.body_font(), canvas.title_font(), fs);
  draw_legend(dl, ax, series, canvas.body_font(), fs);
  canvas.end(out);
  return ax;
}

}  // namespace slidelink::render
