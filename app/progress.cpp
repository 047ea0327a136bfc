#include "app/progress.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>

namespace slidelink::app {

namespace {

// Whole counts as such, a part done to one decimal, rounded down (never ahead of the work).
std::string count(double v) {
  char b[32];
  const double tenths = std::floor(v * 10.0 + 1e-9) / 10.0;
  if (std::abs(tenths - std::round(tenths)) < 1e-9 || v >= 100)
    std::snprintf(b, sizeof b, "%.0f", std::floor(tenths + 1e-9));
  else
    std::snprintf(b, sizeof b, "%.1f", tenths);
  return b;
}

std::string seconds(double s) {
  char b[32];
  if (s < 60)
    std::snprintf(b, sizeof b, "%.1f s", s);
  else
    std::snprintf(b, sizeof b, "%d min %02d s", static_cast<int>(s / 60), static_cast<int>(std::fmod(s, 60.0)));
  return b;
}

// Columns of the terminal on stderr (a longer line would wrap and break the \r redraw).
int columns() {
  winsize ws{};
  if (::ioctl(STDERR_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 8) return ws.ws_col;
  return 80;
}

}  // namespace

Progress::Progress(std::string what, std::string unit, double total, bool quiet)
    : what_(std::move(what)), unit_(std::move(unit)), total_(total),
      shown_(!quiet && ::isatty(STDERR_FILENO)), start_(Clock::now()), last_(start_) {}

Progress::~Progress() { finish(); }

std::string Progress::format(const std::string& what, const std::string& unit, double done, double total,
                             double elapsed_s, double work, const std::string& detail) {
  if (work < 0) work = total > 0 ? done / total : 0.0;
  std::string s = what + ": " + count(done) + "/" + count(total) + " " + unit;
  if (elapsed_s > 0.05 && done > 0) {
    char b[48];
    const double rate = done / elapsed_s;
    std::snprintf(b, sizeof b, rate >= 10 ? "  %.0f %s/s" : "  %.2g %s/s", rate, unit.c_str());
    s += b;
  }
  if (work > 0 && work < 1 && elapsed_s > 0.05) s += "  " + seconds(elapsed_s * (1 - work) / work) + " left";
  if (!detail.empty()) s += "  (" + detail + ")";
  return s;
}

void Progress::update(double done, double work, const std::string& detail) {
  if (!shown_) return;
  const Clock::time_point now = Clock::now();
  std::lock_guard lk(mu_);
  if (finished_) return;
  const bool last = done >= total_;
  if (drawn_ && !last && now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  drawn_ = true;
  std::string s = format(what_, unit_, done, total_, std::chrono::duration<double>(now - start_).count(), work, detail);
  const std::size_t width = static_cast<std::size_t>(columns() - 1);
  if (s.size() > width) s.resize(width);
  std::fprintf(stderr, "\r%s\033[K", s.c_str());
  std::fflush(stderr);
}

void Progress::finish() {
  if (!shown_) return;
  std::lock_guard lk(mu_);
  if (finished_) return;
  finished_ = true;
  if (drawn_) {
    std::fputs("\r\033[K", stderr);
    std::fflush(stderr);
  }
}

}  // namespace slidelink::app
