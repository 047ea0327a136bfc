#include "render/plot.hpp"

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "render/canvas.hpp"

namespace slidelink::render {

namespace {

// Tableau-like, readable on white, distinguishable in print.
constexpr Rgba kSeries[] = {{31, 119, 180, 255}, {214, 39, 40, 255},  {44, 160, 44, 255},
                            {255, 127, 14, 255}, {148, 103, 189, 255}, {140, 86, 75, 255},
                            {227, 119, 194, 255}, {23, 190, 207, 255}};

ImU32 col(Rgba c, int a = 255) { return IM_COL32(c.r, c.g, c.b, a); }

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

PlotAxes render_plot(const std::vector<PlotSeries>& series, const PlotOptions& opt, Image& out) {
  if (series.empty()) throw RenderError("plot: no series");
  double xl = 1e300, xh = -1e300, yl = 1e300, yh = -1e300;
  // A point is drawn when finite and, on a log axis, positive.
  auto shown = [&](double x, double y) {
    return std::isfinite(x) && std::isfinite(y) && (!opt.log_x || x > 0.0) && (!opt.log_y || y > 0.0);
  };
  for (const auto& s : series) {
    if (s.x.size() != s.y.size()) throw RenderError("plot: series '" + s.label + "' x/y sizes differ");
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!shown(s.x[i], s.y[i])) continue;
      xl = std::min(xl, s.x[i]), xh = std::max(xh, s.x[i]);
      yl = std::min(yl, s.y[i]), yh = std::max(yh, s.y[i]);
    }
  }
  if (xl > xh) throw RenderError("plot: no finite data");
  // Log axes: snapped outwards to whole decades.
  auto decades = [](double& lo, double& hi) {
    lo = std::pow(10.0, std::floor(std::log10(lo) + 1e-9));
    hi = std::pow(10.0, std::ceil(std::log10(hi) - 1e-9));
    if (hi <= lo) hi = lo * 10.0;
  };
  if (opt.log_x) {
    decades(xl, xh);
  } else if (xh - xl < 1e-12) {
    xh = xl + 1.0;
  }
  double ystep = 1.0;
  if (opt.log_y) {
    decades(yl, yh);
  } else {
    if (yh - yl < 1e-12) yl -= 1.0, yh += 1.0;
    const double ypad = 0.06 * (yh - yl);
    yl -= ypad, yh += ypad;
    // Snap the y range outwards to ticks; x stays on the data (time starts at 0).
    const std::vector<double> yt0 = nice_ticks(yl, yh, 6);
    ystep = yt0.size() > 1 ? yt0[1] - yt0[0] : 1.0;
    yl = std::floor(yl / ystep + 1e-9) * ystep;
    yh = std::ceil(yh / ystep - 1e-9) * ystep;
  }

  const float fs = std::clamp(static_cast<float>(opt.height) * 0.027f, 10.0f, 24.0f);
  Canvas canvas(opt.width, opt.height, fs);
  ImDrawList* dl = canvas.begin(Rgba{255, 255, 255, 255});
  ImFont* font = canvas.body_font();
  ImFont* tfont = canvas.title_font();

  const std::vector<double> xt = opt.log_x ? decade_ticks(xl, xh, 10) : nice_ticks(xl, xh, 8);
  const std::vector<double> yt = opt.log_y ? decade_ticks(yl, yh, 8) : nice_ticks(yl, yh, 6);
  const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 1.0;
  auto xlabel = [&](double v) { return opt.log_x ? decade_label(v) : tick_label(v, xstep); };
  auto ylabel = [&](double v) { return opt.log_y ? decade_label(v) : tick_label(v, ystep); };
  float ylab_w = 0;
  for (double v : yt) ylab_w = std::max(ylab_w, font->CalcTextSizeA(fs, 1e9f, 0, ylabel(v).c_str()).x);

  PlotAxes ax;
  ax.x0 = xl, ax.x1 = xh, ax.y0 = yl, ax.y1 = yh;
  ax.log_x = opt.log_x, ax.log_y = opt.log_y;
  ax.left = 1.6f * fs + ylab_w + 0.8f * fs;
  ax.right = static_cast<float>(opt.width) - 1.2f * fs;
  ax.top = (opt.title.empty() ? 1.0f : 2.4f) * fs;
  ax.bottom = static_cast<float>(opt.height) - 3.0f * fs;
  if (ax.right - ax.left < 20 || ax.bottom - ax.top < 20) throw RenderError("plot: image too small");

  const ImU32 ink = IM_COL32(20, 20, 20, 255), grid = IM_COL32(225, 225, 225, 255);
  for (double v : xt) dl->AddLine(ImVec2(ax.px(v), ax.top), ImVec2(ax.px(v), ax.bottom), grid, 1.0f);
  for (double v : yt) dl->AddLine(ImVec2(ax.left, ax.py(v)), ImVec2(ax.right, ax.py(v)), grid, 1.0f);
  if (!opt.log_y && yl < 0 && yh > 0) dl->AddLine(ImVec2(ax.left, ax.py(0)), ImVec2(ax.right, ax.py(0)), IM_COL32(170, 170, 170, 255), 1.0f);

  // Curves, clipped to the plot area.
  dl->PushClipRect(ImVec2(ax.left, ax.top), ImVec2(ax.right, ax.bottom), true);
  std::vector<ImVec2> pts;
  for (std::size_t i = 0; i < series.size(); ++i) {
    pts.clear();
    const auto& s = series[i];
    for (std::size_t j = 0; j < s.x.size(); ++j) {
      if (!shown(s.x[j], s.y[j])) continue;
      pts.emplace_back(ax.px(s.x[j]), ax.py(s.y[j]));
    }
    if (pts.size() >= 2)
      dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), col(series_colour(i)), 0, std::max(1.5f, 0.12f * fs));
    if (opt.markers)
      for (const ImVec2& p : pts) dl->AddCircleFilled(p, std::max(2.5f, 0.22f * fs), col(series_colour(i)));
  }
  dl->PopClipRect();

  // Axes box, ticks and labels.
  dl->AddRect(ImVec2(ax.left, ax.top), ImVec2(ax.right, ax.bottom), ink, 0.0f, 0, 1.2f);
  const float tick = 0.35f * fs;
  for (double v : xt) {
    const float x = ax.px(v);
    dl->AddLine(ImVec2(x, ax.bottom), ImVec2(x, ax.bottom - tick), ink, 1.2f);
    const std::string lab = xlabel(v);
    const ImVec2 sz = font->CalcTextSizeA(fs, 1e9f, 0, lab.c_str());
    dl->AddText(font, fs, ImVec2(x - 0.5f * sz.x, ax.bottom + 0.25f * fs), ink, lab.c_str());
  }
  for (double v : yt) {
    const float y = ax.py(v);
    dl->AddLine(ImVec2(ax.left, y), ImVec2(ax.left + tick, y), ink, 1.2f);
    const std::string lab = ylabel(v);
    const ImVec2 sz = font->CalcTextSizeA(fs, 1e9f, 0, lab.c_str());
    dl->AddText(font, fs, ImVec2(ax.left - 0.3f * fs - sz.x, y - 0.5f * sz.y), ink, lab.c_str());
  }
  {
    const ImVec2 sz = font->CalcTextSizeA(fs, 1e9f, 0, opt.x_label.c_str());
    dl->AddText(font, fs, ImVec2(0.5f * (ax.left + ax.right - sz.x), ax.bottom + 1.5f * fs), ink, opt.x_label.c_str());
  }
  {
    // Rotated y label: laid out mid-image (glyphs outside the clip rect
    // would be dropped), then its vertices turned by -90 degrees onto the left margin.
    const ImVec2 sz = font->CalcTextSizeA(fs, 1e9f, 0, opt.y_label.c_str());
    const int v0 = dl->VtxBuffer.Size;
    const ImVec2 mid(0.5f * static_cast<float>(opt.width), 0.5f * static_cast<float>(opt.height));
    const ImVec2 c(0.4f * fs + 0.5f * sz.y, 0.5f * (ax.top + ax.bottom));
    dl->AddText(font, fs, ImVec2(mid.x - 0.5f * sz.x, mid.y - 0.5f * sz.y), ink, opt.y_label.c_str());
    for (int i = v0; i < dl->VtxBuffer.Size; ++i) {
      ImVec2& p = dl->VtxBuffer[i].pos;
      const float dx = p.x - mid.x, dy = p.y - mid.y;
      p = ImVec2(c.x + dy, c.y - dx);
    }
  }
  if (!opt.title.empty()) {
    const ImVec2 sz = tfont->CalcTextSizeA(tfont->FontSize, 1e9f, 0, opt.title.c_str());
    dl->AddText(tfont, tfont->FontSize, ImVec2(0.5f * (ax.left + ax.right - sz.x), 0.5f * fs), ink, opt.title.c_str());
  }
  // Legend, top right inside the axes.
  {
    float lw = 0;
    for (const auto& s : series) lw = std::max(lw, font->CalcTextSizeA(fs, 1e9f, 0, s.label.c_str()).x);
    const float line = 2.0f * fs, pad = 0.5f * fs, row = 1.3f * fs;
    const ImVec2 p1(ax.right - 0.6f * fs, ax.top + 0.6f * fs);
    const ImVec2 p0(p1.x - (lw + line + 3 * pad), p1.y);
    const ImVec2 p2(p1.x, p1.y + row * static_cast<float>(series.size()) + pad);
    dl->AddRectFilled(p0, p2, IM_COL32(255, 255, 255, 230));
    dl->AddRect(p0, p2, IM_COL32(160, 160, 160, 255));
    for (std::size_t i = 0; i < series.size(); ++i) {
      const float y = p0.y + pad + row * (static_cast<float>(i) + 0.5f) - 0.1f * fs;
      dl->AddLine(ImVec2(p0.x + pad, y), ImVec2(p0.x + pad + line, y), col(series_colour(i)), std::max(1.5f, 0.12f * fs));
      dl->AddText(font, fs, ImVec2(p0.x + 2 * pad + line, y - 0.55f * fs), ink, series[i].label.c_str());
    }
  }
  canvas.end(out);
  return ax;
}

}  // namespace slidelink::render
