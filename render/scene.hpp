#pragma once
// The animation frame: the arm, the hub sleeve and the deformed beam of one
// recorded state, with an optional ImGui overlay. Everything that does not
// change between frames (camera, magnification, tip trace, strip chart data)
// is computed once in the constructor; draw() only reads the record.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "render/canvas.hpp"
#include "render/run_record.hpp"

namespace slidelink::render {

// Scene colours (RGB), public so tests can look for them.
namespace palette {
inline constexpr Rgba background{22, 25, 31, 255};
inline constexpr Rgba panel{30, 34, 42, 255};
inline constexpr Rgba frozen{112, 120, 134, 255};
inline constexpr Rgba free_a{59, 154, 225, 255};   // free elements alternate a/b
inline constexpr Rgba free_b{36, 118, 186, 255};
inline constexpr Rgba transition{255, 176, 0, 255};
inline constexpr Rgba transition_outline{255, 255, 255, 255};
inline constexpr Rgba node_free{242, 242, 242, 255};
inline constexpr Rgba node_frozen{160, 166, 176, 255};
inline constexpr Rgba end_mass{229, 72, 77, 255};
inline constexpr Rgba trace{79, 209, 197, 255};
inline constexpr int trace_alpha = 110;  // the tip path is drawn at this opacity
inline constexpr Rgba hub{200, 204, 212, 255};
inline constexpr Rgba arm{74, 82, 98, 255};
}  // namespace palette

class SceneRenderer;

struct SceneOptions {
  double magnify = 0.0;  // deflection magnification; 0 = automatic
  bool overlay = true;   // ImGui panel (text, legend, strip chart)
  bool trace = true;     // faint path of the tip
  bool tile_label = false;  // small "t = ..." label (contact-sheet tiles)
  bool tile_status = false; // ... followed by the free length and the transition element
  std::vector<std::size_t> ghosts;  // frames drawn faint under the current one (start and end positions)
  // Called once the scene is drawn, before the overlay (labels of a figure).
  std::function<void(ImDrawList*, const SceneRenderer&, std::size_t k)> annotate;
  float reserve_right = 0.0f;  // [px] kept clear at the right edge (slidelink serve's controls)
};

// Body font size that suits a frame height. [px]
float font_px_for(int height);

class SceneRenderer {
 public:
  SceneRenderer(const RunRecord& run, int width, int height, const SceneOptions& opt);

  // Draws frame k of the record on `canvas` (same size as given above) into `out`.
  void draw(Canvas& canvas, std::size_t k, Image& out) const;
  // draw() in two halves, so that a caller can add ImGui windows (slidelink
  // serve's controls) that decide k before the scene is drawn:
  // begin_frame(canvas); ...windows...; compose(canvas, k); canvas.end(out).
  void begin_frame(Canvas& canvas) const;
  void compose(Canvas& canvas, std::size_t k) const;

  double magnify() const { return magnify_; }
  std::size_t frames() const { return run_.frames.size(); }
  // Pixel position of a global point / of material point s (from the tail) of frame k.
  Eigen::Vector2d to_pixel(const Eigen::Vector2d& world) const;
  Eigen::Vector2d beam_pixel(std::size_t k, double s) const;
  // Screen rectangle of the scene (right of the overlay panel). [px]
  float view_x0() const { return view_x0_; }
  float panel_width() const { return panel_w_; }
  float beam_width() const { return beam_w_; }

 private:
  void draw_beam(ImDrawList* dl, const FrameState& f) const;
  void draw_ghost(ImDrawList* dl, std::size_t g) const;
  void draw_overlay(Canvas& canvas, std::size_t k) const;
  void panel_status(Canvas& canvas, std::size_t k) const;
  void panel_legend(std::size_t k) const;
  void panel_tip_chart(float fs, std::size_t k) const;

  const RunRecord& run_;
  int width_, height_;
  SceneOptions opt_;
  double magnify_ = 1.0;
  bool show_shoulder_ = false;   // shoulder link + ground + elbow joints
  bool show_pivot_ = false;      // ground joint only (hub turns about the origin)
  float panel_w_ = 0.0f;         // overlay panel width [px]
  float view_x0_ = 0.0f;         // scene viewport left edge [px]
  float beam_w_ = 4.0f;          // beam line width [px]
  double scale_ = 1.0;           // [px/m]
  Eigen::Vector2d centre_world_ = Eigen::Vector2d::Zero();  // world point at the viewport centre [m]
  Eigen::Vector2d centre_px_ = Eigen::Vector2d::Zero();     // viewport centre [px]
  std::vector<Eigen::Vector2f> tip_px_;  // per frame: magnified tip position [px]
  std::vector<float> tip_mm_;            // per frame: tip deflection [mm]
  float tip_mm_lo_ = -1, tip_mm_hi_ = 1;  // strip chart y range [mm]
  std::string title_, subtitle_, mag_text_;
};

}  // namespace slidelink::render
