// Plots and contact sheets.
#include <doctest/doctest.h>

#include <cmath>

#include "helpers.hpp"
#include "render/contact_sheet.hpp"
#include "render/plot.hpp"
#include "render/scene.hpp"

using namespace slidelink;
using namespace slidelink::render;
using namespace slidelink::render::test;

TEST_SUITE("plot") {
  TEST_CASE("nice ticks cover the range in 1-2-5 steps") {
    const auto t = nice_ticks(-6.3, 7.1, 6);
    REQUIRE(t.size() >= 4);
    CHECK(t.front() >= -6.3);
    CHECK(t.back() <= 7.1);
    CHECK(t[1] - t[0] == doctest::Approx(2.5));  // 13.4 / 6 = 2.23 -> 2.5
  }

  TEST_CASE("the curve's pixels lie where the data says") {
    PlotSeries a{"sine", {}, {}}, b{"cosine", {}, {}};
    for (int i = 0; i <= 400; ++i) {
      const double t = 4.0 * i / 400;
      a.x.push_back(t), a.y.push_back(5.0 * std::sin(2 * M_PI * t));
      b.x.push_back(t), b.y.push_back(-3.0 + 2.0 * std::cos(2 * M_PI * t));
    }
    PlotOptions po;
    po.width = 500, po.height = 320, po.title = "test";
    Image img;
    const PlotAxes ax = render_plot({a, b}, po, img);
    REQUIRE(img.width == 500);
    CHECK(ax.x0 <= 0.0);
    CHECK(ax.x1 >= 4.0);
    CHECK(ax.y0 <= -5.0);
    CHECK(ax.y1 >= 5.0);
    // Sample points away from the legend (right top) and crossings: the
    // series colour within 1 px (RGB distance < 40).
    for (const auto& series : {std::pair{&a, 0}, std::pair{&b, 1}})
      for (int i : {20, 55, 130, 210, 260}) {
        const auto* s = series.first;  // not a structured binding: CHECK_MESSAGE captures it
        const int idx = series.second;
        const float x = ax.px(s->x[i]), y = ax.py(s->y[i]);
        CHECK_MESSAGE(nearest_colour2(img, x, y, series_colour(idx), 1) < 40 * 40, s->label << " i=" << i);
      }
    // And not where the data is not: mirror of the sine about y = 0 at a peak.
    const float xm = ax.px(a.x[25]), ym = ax.py(-a.y[25]);
    CHECK(nearest_colour2(img, xm, ym, series_colour(0), 1) > 100 * 100);
    // Title, ticks and labels are dark ink on white.
    long ink = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < static_cast<int>(ax.left) - 2; ++x) ink += img.at(x, y).r < 128;
    CHECK(ink > 100);
  }

  TEST_CASE("contact sheet: a grid of evenly spaced frames") {
    const auto idx = contact_sheet_frames(101, 5);
    CHECK(idx == std::vector<std::size_t>{0, 25, 50, 75, 100});
    const Model m = fig04_model(0.6);
    const RunRecord run = record_run(m, 0.05);
    REQUIRE(run.ok);
    ContactSheetOptions o;
    o.frames = 6, o.columns = 3, o.tile_width = 160, o.tile_height = 90, o.gap = 2;
    const Image sheet = render_contact_sheet(run, o);
    CHECK(sheet.width == 3 * 160 + 4 * 2);
    CHECK(sheet.height == 2 * 90 + 3 * 2);
    // Each tile holds a drawn beam.
    for (int t = 0; t < 6; ++t) {
      const int x0 = 2 + (t % 3) * 162, y0 = 2 + (t / 3) * 92;
      long beam = 0;
      for (int y = y0; y < y0 + 90; ++y)
        for (int x = x0; x < x0 + 160; ++x)
          beam += colour_distance2(sheet.at(x, y), palette::free_a) < 30 * 30 ||
                  colour_distance2(sheet.at(x, y), palette::free_b) < 30 * 30;
      CHECK_MESSAGE(beam > 30, "tile " << t);
    }
  }
}
