// plot-sweep's group colours (issue 33): with more groups than the plot's 8
// series colours, groups 9 and 10 repeated 1 and 2; each must be its own,
// and none the failed runs' mark.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>

#include "sweep/result.hpp"

namespace {

double distance(const std::array<unsigned char, 3>& a, const std::array<unsigned char, 3>& b) {
  double d = 0;
  for (int k = 0; k < 3; ++k) d += (a[k] - b[k]) * (a[k] - b[k]);
  return std::sqrt(d);
}

}  // namespace

TEST_CASE("9 to 24 groups: every group's colour differs from every other's and from the failed mark") {
  using slidelink::sweep::group_colour;
  for (std::size_t n : {9u, 10u, 12u, 16u, 24u}) {
    double closest = 1e9;
    for (std::size_t i = 0; i < n; ++i) {
      CHECK(distance(group_colour(i, n), slidelink::sweep::kFailedColour) > 60);
      for (std::size_t j = i + 1; j < n; ++j) closest = std::min(closest, distance(group_colour(i, n), group_colour(j, n)));
    }
    MESSAGE(n << " groups: the closest two colours are " << closest << " apart (RGB)");
    CHECK(closest > 25);
  }
}
