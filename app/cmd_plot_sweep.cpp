// plot-sweep (issue 17, docs/sweep.md): a column of DIR/summary.csv against
// one axis, one line per value of another, drawn by render_plot like `plot`.
// Part of the render module (app/CMakeLists.txt).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <new>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "app/sweep_args.hpp"
#include "core/atomic_file.hpp"
#include "render/plot.hpp"
#include "render/png_io.hpp"
#include "sweep/result.hpp"

namespace slidelink::app {

namespace plot_sweep_cli {  // named: the module's unity build has other fail()s
namespace {

using namespace slidelink::render;

int fail(const std::string& msg, int code) {
  std::fprintf(stderr, "slidelink plot-sweep: error: %s\n", msg.c_str());
  return code;
}

// One CSV record (RFC 4180 quotes, as summary.csv writes them).
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') out.back() += '"', ++i;
      else if (c == '"') quoted = false;
      else out.back() += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

bool to_number(const std::string& s, double& x) {
  if (s.empty()) return false;
  char* end = nullptr;
  x = std::strtod(s.c_str(), &end);
  return *end == 0 && std::isfinite(x);
}

int plot_sweep(const PlotSweepArgs& a) {
  std::string dir = a.dir;
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  PlotOptions po;
  {
    int n = 0;
    if (std::sscanf(a.size.c_str(), "%dx%d%n", &po.width, &po.height, &n) != 2 || n != static_cast<int>(a.size.size()) ||
        po.width < 16 || po.height < 16 || po.width > 8192 || po.height > 8192)
      return fail("--size '" + a.size + "': expected WxH, 16..8192", bad_input);
  }
  sweep::Plan plan;
  try {
    plan = sweep::read_plan(dir);
  } catch (const LoadError& e) {
    return fail(e.what(), bad_input);
  }
  std::ifstream in(sweep::summary_path(dir));
  if (!in) return fail("no " + sweep::summary_path(dir) + " (slidelink sweep-collect " + dir + " builds it)", bad_input);
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = split_csv(line);
  auto column = [&](const std::string& name) -> int {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    return -1;
  };
  std::set<std::string> axes;
  std::string axis_list;
  for (const sweep::Axis& ax : plan.axes) axes.insert(ax.key), axis_list += (axis_list.empty() ? "" : ", ") + ax.key;
  for (const std::string& k : axes)  // a summary of an earlier plan of this folder
    if (column(k) < 0)
      return fail(sweep::summary_path(dir) + " has no column " + k + " of " + sweep::plan_path(dir) +
                      " (slidelink sweep-collect " + dir + " rebuilds it)",
                  bad_input);
  if (!axes.count(a.x)) return fail("--x '" + a.x + "': not an axis of the sweep (" + axis_list + ")", bad_input);
  if (!a.group.empty() && !axes.count(a.group))
    return fail("--group '" + a.group + "': not an axis of the sweep (" + axis_list + ")", bad_input);
  if (a.group == a.x) return fail("--group is the --x axis", bad_input);
  const int ycol = column(a.y);
  if (ycol < 0 || axes.count(a.y) || a.y == "index" || a.y == "run" || a.y == "status" || a.y == "cause") {
    std::string cols;
    for (std::size_t i = static_cast<std::size_t>(column("t_end_s")); i < header.size(); ++i) cols += (cols.empty() ? "" : ", ") + header[i];
    return fail("--y '" + a.y + "': not a summary column (" + cols + ")", bad_input);
  }
  std::map<std::string, std::string> where;
  for (const std::string& w : a.where) {
    const auto eq = w.find('=');
    if (eq == std::string::npos || !axes.count(w.substr(0, eq)))
      return fail("--where '" + w + "': expected AXIS=VALUE for an axis of the sweep (" + axis_list + ")", bad_input);
    where[w.substr(0, eq)] = w.substr(eq + 1);
  }
  const int xcol = column(a.x), gcol = a.group.empty() ? -1 : column(a.group), scol = column("status");
  // Rows kept, and the axes that still vary among them.
  std::vector<std::vector<std::string>> rows;
  std::map<std::string, std::set<std::string>> seen;
  for (std::string l; std::getline(in, l);) {
    if (l.empty()) continue;
    std::vector<std::string> r = split_csv(l);
    if (r.size() != header.size()) return fail(sweep::summary_path(dir) + ": a row with " + std::to_string(r.size()) + " fields", io_error);
    bool keep = true;
    for (const auto& [k, v] : where) keep = keep && r[static_cast<std::size_t>(column(k))] == v;
    if (!keep) continue;
    for (const std::string& k : axes) seen[k].insert(r[static_cast<std::size_t>(column(k))]);
    rows.push_back(std::move(r));
  }
  if (rows.empty()) return fail("no run matches the --where filters", bad_input);
  for (const auto& [k, vals] : seen)
    if (k != a.x && k != a.group && vals.size() > 1)
      return fail("axis " + k + " has " + std::to_string(vals.size()) + " values among the runs: draw it with --group " + k +
                      " or pick one with --where " + k + "=VALUE",
                  bad_input);
  // One series per group value, in the axis' order.
  std::vector<std::string> groups{""};
  if (gcol >= 0) {
    groups.clear();
    for (const sweep::Axis& ax : plan.axes)
      if (ax.key == a.group)
        for (const auto& v : ax.values)
          if (seen[a.group].count(sweep::value_text(v))) groups.push_back(sweep::value_text(v));
  }
  std::vector<PlotSeries> series;
  int skipped = 0;
  std::vector<double> failed_x;  // runs that ran and failed (or crashed): marked, not left out
  for (const std::string& g : groups) {
    std::vector<std::pair<double, double>> pts;
    for (const auto& r : rows) {
      if (gcol >= 0 && r[static_cast<std::size_t>(gcol)] != g) continue;
      double x = 0, y = 0;
      if (!to_number(r[static_cast<std::size_t>(xcol)], x)) return fail("--x " + a.x + ": value '" + r[static_cast<std::size_t>(xcol)] + "' is not a number", bad_input);
      const std::string& status = r[static_cast<std::size_t>(scol)];
      if (status != "ok" || !to_number(r[static_cast<std::size_t>(ycol)], y)) {
        if (status == "failed" || status == "crashed") failed_x.push_back(x);
        else ++skipped;
        continue;
      }
      pts.emplace_back(x, y);
    }
    std::sort(pts.begin(), pts.end());
    PlotSeries s;
    s.label = gcol >= 0 ? a.group + " = " + g : a.y;
    for (const auto& [x, y] : pts) s.x.push_back(x), s.y.push_back(y);
    // More groups than the 8 series colours: each its own hue (they repeated from the 9th).
    if (groups.size() > 8) {
      const auto c = sweep::group_colour(static_cast<std::size_t>(&g - groups.data()), groups.size());
      s.colour = Rgba{c[0], c[1], c[2], 255};
    }
    series.push_back(std::move(s));  // an empty group too: its colour is its own, and the legend says it has no value
  }
  const bool any = std::any_of(series.begin(), series.end(), [](const PlotSeries& s) { return !s.x.empty(); });
  if (!any) return fail("no ok run has a value of " + a.y, numerical_failure);
  for (PlotSeries& s : series)
    if (s.x.empty()) s.label += " (no value)";
  if (!failed_x.empty()) {
    // Failed runs have no y: marked at the bottom of the range the ok runs span, one marker each.
    double y_floor = INFINITY;
    for (const PlotSeries& s : series)
      for (double y : s.y)
        if (!a.log_y || y > 0) y_floor = std::min(y_floor, y);
    PlotSeries f;
    f.label = std::to_string(failed_x.size()) + " failed run" + (failed_x.size() > 1 ? "s" : "") + " (no value, at the bottom)";
    f.colour = Rgba{sweep::kFailedColour[0], sweep::kFailedColour[1], sweep::kFailedColour[2], 255};
    f.line = false;
    for (double x : failed_x) f.x.push_back(x), f.y.push_back(y_floor);
    series.push_back(std::move(f));
  }
  po.x_label = a.x;
  po.y_label = a.y;
  po.markers = true;
  po.log_x = a.log_x, po.log_y = a.log_y;
  po.title = !a.title.empty() ? a.title : !plan.description.empty() ? plan.description : plan.name;
  const std::string png = a.png.empty() ? dir + "/" + a.y + "_vs_" + a.x + ".png" : a.png;
  try {
    Image img;
    render_plot(series, po, img);
    write_png(png, img);
  } catch (const RenderError& e) {
    return fail(e.what(), io_error);
  }
  if (!failed_x.empty())
    std::fprintf(stderr, "slidelink plot-sweep: %zu failed runs marked at the bottom of the plot\n", failed_x.size());
  if (skipped) std::fprintf(stderr, "slidelink plot-sweep: %d runs without a value (missing or empty) left out\n", skipped);
  return ok;
}

}  // namespace
}  // namespace plot_sweep_cli

// The module's entry point (looked up by app/cmd_sweep.cpp), answering as run_cli does.
extern "C" int slidelink_draw_plot_sweep(const PlotSweepArgs* a) {
  remove_temporaries_on_signal();
  try {
    return plot_sweep_cli::plot_sweep(*a);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "slidelink: error: out of memory (nothing written)\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "slidelink: error: %s (nothing written)\n", e.what());
  }
  return io_error;
}

}  // namespace slidelink::app
