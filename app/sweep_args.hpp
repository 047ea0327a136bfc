#pragma once
// plot-sweep's arguments: parsed in the executable (app/cmd_sweep.cpp), drawn
// by the render module (app/cmd_plot_sweep.cpp).

#include <string>
#include <vector>

namespace slidelink::app {

struct PlotSweepArgs {
  std::string dir, x, y, group, png, size = "1000x620", title;
  std::vector<std::string> where;  // KEY=VALUE: only runs with this axis value
  bool log_x = false, log_y = false;
};

}  // namespace slidelink::app
