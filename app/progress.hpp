#pragma once
// The progress line of long work (render, converge, estimate, figures): done /
// total, rate and time left on stderr, only when stderr is a terminal and the
// command is not quiet (-q); so pipes, logs and CI see nothing of it. One
// component for the executable and the render module (both compile it).

#include <chrono>
#include <mutex>
#include <string>

namespace slidelink::app {

class Progress {
 public:
  // `what` prefixes the line ("render"), `unit` names what is counted ("frames").
  // Shown when !quiet and stderr is a terminal; otherwise every call is a no-op.
  Progress(std::string what, std::string unit, double total, bool quiet);
  ~Progress();  // finish()
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  bool shown() const { return shown_; }
  // `done` of the total units; `work` the fraction of the expected work done,
  // which the time left is reckoned from (negative: done / total). Redraws at
  // most every 100 ms (the first call and the last unit always); thread-safe.
  void update(double done, double work = -1.0, const std::string& detail = {});
  void finish();  // erases the line (once)

  // The line for a state, without the terminal control (tests, and update()).
  static std::string format(const std::string& what, const std::string& unit, double done, double total,
                            double elapsed_s, double work, const std::string& detail);

 private:
  using Clock = std::chrono::steady_clock;
  std::string what_, unit_;
  double total_;
  bool shown_;
  bool drawn_ = false, finished_ = false;
  Clock::time_point start_, last_;
  std::mutex mu_;
};

}  // namespace slidelink::app
