#pragma once
// Offscreen drawing surface: an OSMesa GL context (software, no display, no
// GPU) plus a Dear ImGui context without a platform backend. Everything -
// scene, overlay, plots - is built as ImGui draw lists (whose lines and fills
// are anti-aliased by a one-pixel feathered fringe, so no MSAA is needed) and
// rasterised by GL through a small renderer of ImDrawData of our own
// (Debian's ImGui OpenGL3 backend loads libGL and fails on OSMesa).
//
// Only this class and canvas.cpp know about GL or OSMesa.

#include <functional>
#include <memory>
#include <string>

#include "render/image.hpp"

struct ImDrawList;
struct ImFont;
struct ImGuiIO;

namespace slidelink::render {

// First existing file of $SLIDELINK_FONT, the project's assets/ and Debian's
// fonts-dejavu-core; throws RenderError naming every place tried.
std::string find_font();

// Where the last frame's time went (render_bench's profile). [ms]
struct CanvasTimings {
  double build_ms = 0;   // begin() to the end of ImGui::Render(): the caller's draw lists, ImGui's layout
  double submit_ms = 0;  // GL calls (llvmpipe bins the triangles)
  double raster_ms = 0;  // glReadPixels: waiting for the rasteriser, the copy into the caller's image
  double copy_ms = 0;    // any further copy (none: frames are read straight into the image)
  long cache_hits = 0, cache_misses = 0, cache_unsafe = 0;  // static-layer uses since construction
};

class Canvas {
 public:
  // font_px: height of the body font in pixels (a title font is 1.35x).
  Canvas(int width, int height, float font_px);
  ~Canvas();
  Canvas(const Canvas&) = delete;
  Canvas& operator=(const Canvas&) = delete;

  int width() const;
  int height() const;
  float font_px() const;
  ImFont* body_font() const;
  ImFont* title_font() const;

  // Starts a frame (makes this canvas' GL and ImGui contexts current) and
  // clears to `background`. Draw the scene into the returned list (under any
  // ImGui window), call ImGui:: window functions for overlays, then end().
  // `panel` (x0, y0, x1, y1 in px, may be empty) is pre-filled with
  // `panel_colour` by a scissored clear: a large opaque rectangle through the
  // blended, textured ImGui path is slow on llvmpipe (docs/performance-notes.md).
  ImDrawList* begin(Rgba background, const float* panel = nullptr, Rgba panel_colour = {});
  // Rasterises the frame and copies it into `out` (resized if needed). Alpha
  // is not meaningful (the writers use RGB only).
  void end(Image& out);
  // end(), but only when the frame's draw data (and clear colours) differ
  // from the last one this drew: false, and `out` left as it was, when they
  // do not. A frame after input often draws the same (slidelink serve).
  bool end_if_changed(Image& out);
  // Ends a frame begun with begin() without rasterising it: ImGui still takes
  // its input (a click's press and release need a frame each).
  void discard();
  // Interactive use (slidelink serve): `f` sets this canvas' mouse, keys and
  // time step in begin(), before ImGui's new frame. Without it every frame
  // has no mouse and a 1/30 s step.
  void set_input(std::function<void(ImGuiIO&)> f);
  // Interactive use: end_if_changed() rasterises only the 64x64 tiles whose
  // triangles (in drawing order), clip rectangles and clears differ from the
  // last frame it drew, the rest of the buffer kept (a timeline drag changes
  // a fifth of a 720p frame; docs/serve.md). end() always draws everything.
  void set_partial(bool on);

  // Static layer: ImGui draw commands between static_begin(dl) and
  // static_end(dl) (in any draw list) that are the same as the last frame's
  // are not drawn again; their pixels (with the clears under them) are copied
  // in from the frame that drew them. Used only where that gives the same
  // pixels as drawing everything: no other command drawn before a static one
  // may touch its bounding box (checked each frame; otherwise the frame is
  // drawn in full). Each frame's clears must then be the same too.
  static void static_begin(ImDrawList* dl);
  static void static_end(ImDrawList* dl);
  // Off: every command is drawn every frame (the tests' reference).
  void set_static_layer(bool on);
  const CanvasTimings& timings() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace slidelink::render
