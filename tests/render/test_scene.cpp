// Scene and overlay pixels against the model: where the transition element
// is, where the deformed beam is, that the panel has text.
#include <doctest/doctest.h>

#include <imgui.h>

#include <cmath>

#include "core/shape.hpp"
#include "helpers.hpp"
#include "render/canvas.hpp"
#include "render/scene.hpp"

using namespace slidelink;
using namespace slidelink::render;
using namespace slidelink::render::test;

namespace {

double seg_distance(Eigen::Vector2d p, Eigen::Vector2d a, Eigen::Vector2d b) {
  const Eigen::Vector2d d = b - a;
  const double t = std::clamp((p - a).dot(d) / std::max(d.squaredNorm(), 1e-12), 0.0, 1.0);
  return (p - (a + t * d)).norm();
}

bool is_beam_colour(const Image& img, double x, double y) {
  for (Rgba c : {palette::free_a, palette::free_b, palette::transition})
    if (nearest_colour2(img, x, y, c, 1) < 30 * 30) return true;
  return false;
}

}  // namespace

TEST_SUITE("scene") {
  TEST_CASE("the transition element's colour appears where the model puts the transition element") {
    const Model m = fig04_model(2.05);
    const RunRecord run = record_run(m, 0.1);
    REQUIRE(run.ok);
    REQUIRE(run.frames.size() == 21);
    const std::size_t k = 20;  // t = 2.0 s: L = 2.4 m, exit inside element 2 (1-based)
    const FrameState& f = run.frames[k];
    CHECK(f.t == doctest::Approx(2.0).epsilon(1e-12));
    REQUIRE(f.mesh.transition == 1);
    CHECK(f.mesh.transition_free == doctest::Approx(0.6).epsilon(1e-9));

    SceneOptions so;
    so.overlay = false;
    so.trace = false;
    const int W = 480, H = 270;
    Canvas canvas(W, H, font_px_for(H));
    const SceneRenderer scene(run, W, H, so);
    Image img;
    scene.draw(canvas, k, img);
    REQUIRE(img.width == W);

    const double l = m.element_length, s_exit = m.beam.length - f.kin.L.q;
    // Inside the free part of the transition element: its colour (RGB distance < 30 within 1 px).
    for (double u : {0.3, 0.5, 0.7}) {
      const Eigen::Vector2d p = scene.beam_pixel(k, s_exit + u * f.mesh.transition_free);
      CHECK(nearest_colour2(img, p.x(), p.y(), palette::transition, 1) < 30 * 30);
    }
    // Mid free elements: not the transition colour (distance > 80).
    for (double s : {2.5 * l, 3.5 * l}) {
      const Eigen::Vector2d p = scene.beam_pixel(k, s);
      CHECK(nearest_colour2(img, p.x(), p.y(), palette::transition, 1) > 80 * 80);
    }
    // Every transition-coloured pixel lies on the transition element (within
    // half the line width + outline + 2 px of its centre line).
    std::vector<Eigen::Vector2d> line;
    const int i = f.mesh.transition;
    for (int j = 0; j <= 200; ++j) line.push_back(scene.beam_pixel(k, (i + j / 200.0) * l));
    long count = 0, stray = 0;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        if (colour_distance2(img.at(x, y), palette::transition) > 20 * 20) continue;
        ++count;
        double d = 1e9;
        for (std::size_t j = 1; j < line.size(); ++j)
          d = std::min(d, seg_distance({x + 0.5, y + 0.5}, line[j - 1], line[j]));
        if (d > 0.5 * scene.beam_width() + 4.0) ++stray;
      }
    const double visible_len_px = (scene.beam_pixel(k, (i + 1) * l) - scene.beam_pixel(k, i * l)).norm();
    CHECK(count > static_cast<long>(0.5 * visible_len_px));
    CHECK(stray == 0);
  }

  TEST_CASE("the beam's pixels follow the computed deformed shape, not the undeformed axis") {
    const Model m = fig04_model(1.0);
    const RunRecord run = record_run(m, 0.05);
    REQUIRE(run.ok);
    // The frame of largest tip deflection.
    std::size_t k = 0;
    for (std::size_t j = 0; j < run.frames.size(); ++j)
      if (std::abs(run.tip_deflection(j)) > std::abs(run.tip_deflection(k))) k = j;
    SceneOptions so;
    so.overlay = false;
    so.trace = false;
    const int W = 640, H = 360;
    Canvas canvas(W, H, font_px_for(H));
    const SceneRenderer scene(run, W, H, so);
    CHECK(scene.magnify() > 1.0);
    Image img;
    scene.draw(canvas, k, img);
    const FrameState& f = run.frames[k];
    const double l = m.element_length, s_exit = m.beam.length - f.kin.L.q;
    int displaced = 0;
    for (int j = 1; j < 20; ++j) {
      const double s = s_exit + (m.beam.length - s_exit) * j / 20.0;
      if (std::abs(std::remainder(s, l)) < 0.04 * l) continue;  // node dots are white
      const Eigen::Vector2d p = scene.beam_pixel(k, s);
      CHECK_MESSAGE(is_beam_colour(img, p.x(), p.y()), "s = " << s);
      const Eigen::Vector2d straight = scene.to_pixel(f.kin.o + (f.kin.S + s) * f.kin.e1);
      if ((p - straight).norm() > 3.0 * scene.beam_width()) {
        ++displaced;
        CHECK(nearest_colour2(img, straight.x(), straight.y(), palette::background, 0) < 12 * 12);
      }
    }
    CHECK(displaced >= 3);
  }

  TEST_CASE("inside an element the beam is the Hermite curve, not the chord between nodes") {
    // Two elements; nodes with w = 0 but slopes of opposite sign: the chord
    // is the hub axis, the curve bulges by l/8 * (slope difference) mid-element.
    const Model m = fig04_model(1.0, R"({"beam": {"elements": 2},
        "joints": {"slide": {"profile": "hold", "start": 3.3, "rate": null}}})");
    const RunRecord run = synthetic_record(m, {0.0}, [&](double) {
      Eigen::VectorXd q = Eigen::VectorXd::Zero(m.dofs);
      q[3] = 0.05, q[5] = -0.05;  // slopes of nodes 1, 2 [rad]
      return q;
    });
    SceneOptions so;
    so.overlay = false;
    so.magnify = 10.0;
    const int W = 480, H = 270;
    Canvas canvas(W, H, font_px_for(H));
    const SceneRenderer scene(run, W, H, so);
    Image img;
    scene.draw(canvas, 0, img);
    const double l = m.element_length;
    const double s_mid = 1.5 * l;  // middle of the free element 2
    const FrameState& f = run.frames[0];
    CHECK(shape_at(m, f.q, s_mid, f.kin.L.q).w == doctest::Approx(0.1 * l / 8).epsilon(1e-9));
    const Eigen::Vector2d curve = scene.beam_pixel(0, s_mid);
    const Eigen::Vector2d chord = scene.to_pixel(f.kin.o + (f.kin.S + s_mid) * f.kin.e1);
    REQUIRE((curve - chord).norm() > 3.0 * scene.beam_width());
    CHECK(is_beam_colour(img, curve.x(), curve.y()));
    CHECK(nearest_colour2(img, chord.x(), chord.y(), palette::background, 0) < 12 * 12);
  }

  TEST_CASE("an end mass is drawn only when the case has one") {
    const int W = 320, H = 180;
    Canvas canvas(W, H, font_px_for(H));
    SceneOptions so;
    so.overlay = false;
    for (double me : {0.0, 0.5}) {
      const Model m = fig04_model(0.2, R"({"beam": {"end_mass": )" + std::to_string(me) + "}}");
      const RunRecord run = record_run(m, 0.1);
      REQUIRE(run.ok);
      const SceneRenderer scene(run, W, H, so);
      Image img;
      scene.draw(canvas, 1, img);
      long red = 0;
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) red += colour_distance2(img.at(x, y), palette::end_mass) < 25 * 25;
      const Eigen::Vector2d tip = scene.beam_pixel(1, m.beam.length);
      if (me > 0) {
        CHECK(red > 20);
        CHECK(nearest_colour2(img, tip.x(), tip.y(), palette::end_mass, 1) < 25 * 25);
      } else {
        CHECK(red == 0);
      }
    }
  }
}

TEST_SUITE("overlay") {
  TEST_CASE("the overlay panel has text; without it the same region is empty") {
    const Model m = fig04_model(0.3);
    const RunRecord run = record_run(m, 0.1);
    REQUIRE(run.ok);
    const int W = 640, H = 360;
    Canvas canvas(W, H, font_px_for(H));
    long bright[2] = {0, 0};
    float panel = 0;
    for (int on = 0; on < 2; ++on) {
      SceneOptions so;
      so.overlay = on == 1;
      const SceneRenderer scene(run, W, H, so);
      if (on) panel = scene.panel_width();
      Image img;
      scene.draw(canvas, 2, img);
      // The panel's first lines (title, values): light text on dark.
      for (int y = 0; y < static_cast<int>(6 * canvas.font_px()); ++y)
        for (int x = 0; x < static_cast<int>(panel > 0 ? panel : 0.26 * W); ++x) {
          const Rgba c = img.at(x, y);
          bright[on] += (c.r + c.g + c.b) > 3 * 170;
        }
    }
    CHECK(panel > 100.0f);
    CHECK(bright[1] > 150);  // a few lines of glyphs (10 px font: thin strokes)
    CHECK(bright[0] == 0);
  }

  TEST_CASE("the overlay's static layer gives the pixels of drawing everything, frame after frame") {
    // Issue 19: the panel's unchanging parts are drawn once and copied in
    // after that. The reference is the same canvas code with the layer off
    // (every command drawn in order, as before the layer existed).
    const Model m = fig04_model(1.2);
    const RunRecord run = record_run(m, 0.05);
    REQUIRE(run.ok);
    const int W = 480, H = 270;
    Canvas fast(W, H, font_px_for(H)), full(W, H, font_px_for(H));
    full.set_static_layer(false);
    for (int unsafe = 0; unsafe < 2; ++unsafe) {
      SceneOptions so;
      // A scene primitive over the panel, drawn before it: copying the layer
      // in would not be exact, so the canvas must draw everything.
      if (unsafe)
        so.annotate = [](ImDrawList* dl, const SceneRenderer&, std::size_t) {
          dl->AddRectFilled(ImVec2(2, 2), ImVec2(60, 200), IM_COL32(200, 40, 40, 128));
        };
      const SceneRenderer scene(run, W, H, so);
      const CanvasTimings before = fast.timings();
      Image a, b;
      long differing = 0;
      for (std::size_t k = 0; k < run.frames.size(); ++k) {
        scene.draw(fast, k, a);
        scene.draw(full, k, b);
        differing += a.rgba != b.rgba;
      }
      CHECK(differing == 0);
      const CanvasTimings& after = fast.timings();
      if (unsafe) {
        CHECK(after.cache_unsafe - before.cache_unsafe == static_cast<long>(run.frames.size()));
      } else {
        // Mostly copied (a frame whose changing text comes within a pixel
        // of a static line is drawn in full).
        CHECK(after.cache_hits - before.cache_hits >= static_cast<long>(run.frames.size()) / 2);
      }
    }
  }
}
