// Canvas::set_partial (the served view's rasteriser, docs/serve.md): drawing
// only the changed 64x64 tiles over the last frame gives the same pixels as
// drawing every frame whole, over a scrub through a run with the controls.
// The reference is the whole-frame path the render tests check.
#include <doctest/doctest.h>

#include "core/load.hpp"
#include "render/canvas.hpp"
#include "render/scene.hpp"
#include "serve/panel.hpp"

using namespace slidelink;

TEST_CASE("partial rasterisation: the changed tiles over the last frame equal the whole frame drawn anew") {
  const Model m = load_case(std::string(SLIDELINK_SOURCE_DIR) + "/cases/fig07_deploy_rotate.json");
  auto rec = std::make_shared<render::RunRecord>(render::record_run(m, m.output_interval));
  const int w = 640, h = 360;
  render::Canvas whole(w, h, render::font_px_for(h)), part(w, h, render::font_px_for(h));
  part.set_partial(true);
  render::SceneOptions so;
  so.reserve_right = serve::panel_width(w);
  render::SceneRenderer scene(*rec, w, h, so);
  serve::RunOutcome shown;
  shown.record = rec;
  serve::PanelView pv;
  pv.shown = &shown;
  pv.width = w, pv.height = h;
  pv.scene_magnify = scene.magnify();
  serve::PanelState ps_whole, ps_part;
  ps_whole.draft = ps_part.draft = *m.source;
  serve::Layout layout;
  render::Image a, b;
  const std::size_t n = rec->frames.size();
  int differing = 0, drawn = 0;
  // Forward in small steps (a drag), then jumps back and forth.
  const std::size_t ks[] = {0, 1, 2, 3, 5, 8, 13, 40, 41, 200, 100, n - 1, n / 2, n / 2, 7, 0};
  for (const std::size_t k : ks) {
    ps_whole.t = ps_part.t = rec->frames[k].t;
    scene.begin_frame(whole);
    serve::draw_panel(ps_whole, pv, layout);
    scene.compose(whole, k);
    whole.end(a);
    scene.begin_frame(part);
    serve::draw_panel(ps_part, pv, layout);
    scene.compose(part, k);
    if (part.end_if_changed(b)) ++drawn;
    REQUIRE(a.width == b.width);
    if (a.rgba != b.rgba) ++differing;
  }
  CHECK(drawn >= 12);  // each new time draws (the repeated one need not)
  CHECK(differing == 0);
}
