// The progress line's text (app/progress.hpp); whether it is drawn at all is
// tests/progress_tty.sh's part (a pseudo-terminal against a pipe).
#include <doctest/doctest.h>

#include <unistd.h>

#include "app/progress.hpp"

using slidelink::app::Progress;

TEST_CASE("progress line: done / total, rate, time left from the work done") {
  // 120 of 301 frames in 2 s: 60 frames/s, 181 frames left at that rate: 3.0 s.
  CHECK(Progress::format("render", "frames", 120, 301, 2.0, -1, "") ==
        "render: 120/301 frames  60 frames/s  3.0 s left");
  // Runs of unequal cost: the time left follows the work (3/4 done after 6 s: 2 s left), not the count.
  CHECK(Progress::format("converge", "runs", 2.5, 5, 6.0, 0.75, "n = 32") ==
        "converge: 2.5/5 runs  0.42 runs/s  2.0 s left  (n = 32)");
  // A part done shows to a tenth, rounded down: 0.999 of a run is not yet one.
  CHECK(Progress::format("converge", "runs", 0.999, 4, 1.0, 0.2, "") ==
        "converge: 0.9/4 runs  1 runs/s  4.0 s left");
  // Nothing to reckon from yet, and nothing left at the end.
  CHECK(Progress::format("figures", "tasks", 0, 40, 0.0, -1, "") == "figures: 0/40 tasks");
  CHECK(Progress::format("figures", "tasks", 40, 40, 3.0, -1, "") == "figures: 40/40 tasks  13 tasks/s");
  CHECK(Progress::format("estimate", "runs", 1, 5, 100.0, 0.4, "") ==
        "estimate: 1/5 runs  0.01 runs/s  2 min 30 s left");
}

TEST_CASE("progress line: off when stderr is not a terminal (ctest's pipe) or with -q") {
  Progress quiet("x", "units", 10, true);
  CHECK_FALSE(quiet.shown());
  Progress piped("x", "units", 10, false);
  CHECK(piped.shown() == static_cast<bool>(isatty(2)));
  piped.update(5);  // a no-op off a terminal
  piped.finish();
}
