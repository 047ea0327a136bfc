#include "render/scene.hpp"

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "render/im_colour.hpp"
#include "core/shape.hpp"

namespace slidelink::render {

namespace {

ImVec2 iv(const Eigen::Vector2d& p) { return ImVec2(static_cast<float>(p.x()), static_cast<float>(p.y())); }

// The 1-2-5 x 10^k nearest to x in ratio (x > 0).
double nice_round(double x) {
  const double p = std::pow(10.0, std::floor(std::log10(x)));
  double best = p, err = 1e300;
  for (double f : {1.0, 2.0, 5.0, 10.0})
    if (std::abs(std::log(f * p / x)) < err) err = std::abs(std::log(f * p / x)), best = f * p;
  return best;
}

}  // namespace

float font_px_for(int height) { return std::clamp(static_cast<float>(height) * 0.022f, 10.0f, 26.0f); }

SceneRenderer::SceneRenderer(const RunRecord& run, int width, int height, const SceneOptions& opt)
    : run_(run), width_(width), height_(height), opt_(opt) {
  if (run.frames.empty()) throw RenderError("scene: the run has no frames");
  const Model& m = run.model;
  const double Lt = m.beam.length;
  show_shoulder_ = m.arm.shoulder_length > 0.0;
  show_pivot_ = !show_shoulder_ && m.rotates;
  panel_w_ = opt.overlay ? std::clamp(0.26f * static_cast<float>(width), 150.0f, 380.0f) : 0.0f;
  if (panel_w_ > 0.5f * static_cast<float>(width)) panel_w_ = 0.5f * static_cast<float>(width);
  view_x0_ = panel_w_;
  beam_w_ = std::max(2.5f, static_cast<float>(std::min(width, height)) * 0.009f);

  // Deflection magnification: the largest deflection of the run drawn as
  // ~10% of the motion's extent, rounded to 1-2-5, never below 1.
  double w_max = 0.0;
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
  auto grow = [&](const Eigen::Vector2d& p) { lo = lo.cwiseMin(p), hi = hi.cwiseMax(p); };
  const int samples_per_el = 4;
  for (const FrameState& f : run.frames) {
    for (int i = 0; i < m.beam.elements * samples_per_el + 1; ++i) {
      const double s = Lt * i / (m.beam.elements * samples_per_el);
      w_max = std::max(w_max, std::abs(shape_at(m, f.q, s, f.kin.L.q).w));
    }
    grow(f.kin.o + f.kin.S * f.kin.e1);
    grow(f.kin.o + (f.kin.S + Lt) * f.kin.e1);
    grow(f.kin.o);
    grow(f.kin.o + m.hub.length * f.kin.e1);
  }
  if (show_shoulder_ || show_pivot_) grow(Eigen::Vector2d::Zero());
  const double extent = std::max((hi - lo).maxCoeff(), 1e-6);
  if (opt.magnify > 0.0) {
    magnify_ = opt.magnify;
  } else {
    magnify_ = w_max > 0.0 ? std::max(1.0, nice_round(0.10 * extent / w_max)) : 1.0;
  }
  // Bounding box of the whole motion as drawn (deformed, magnified): a
  // camera fixed for the run, so it never jumps.
  for (const FrameState& f : run.frames)
    for (int i = 0; i <= m.beam.elements * samples_per_el; ++i)
      grow(global_point(m, f.kin, f.q, Lt * i / (m.beam.elements * samples_per_el), magnify_));
  const double vw = std::max(width - view_x0_ - std::max(opt.reserve_right, 0.0f), 16.0f), vh = height;
  const double margin = 0.06 * std::min(vw, vh) + 3.0 * beam_w_;  // [px], room for discs and joints
  const Eigen::Vector2d size = (hi - lo).cwiseMax(1e-6);
  scale_ = std::min((vw - 2 * margin) / size.x(), (vh - 2 * margin) / size.y());
  if (!(scale_ > 0.0)) scale_ = 1.0;
  centre_world_ = 0.5 * (lo + hi);
  centre_px_ = {view_x0_ + 0.5 * vw, 0.5 * vh};

  tip_px_.reserve(run.frames.size());
  tip_mm_.reserve(run.frames.size());
  for (std::size_t k = 0; k < run.frames.size(); ++k) {
    tip_px_.push_back(beam_pixel(k, Lt).cast<float>());
    tip_mm_.push_back(static_cast<float>(1e3 * run.tip_deflection(k)));
  }
  const auto [mn, mx] = std::minmax_element(tip_mm_.begin(), tip_mm_.end());
  const float span = std::max({std::abs(*mn), std::abs(*mx), 1e-3f});
  tip_mm_lo_ = std::min(*mn, 0.0f) - 0.08f * span;
  tip_mm_hi_ = std::max(*mx, 0.0f) + 0.08f * span;

  title_ = m.name;
  subtitle_ = m.description;
  char buf[96];
  std::snprintf(buf, sizeof buf, "deflection \u00d7%g", magnify_);
  mag_text_ = buf;
}

Eigen::Vector2d SceneRenderer::to_pixel(const Eigen::Vector2d& p) const {
  return {centre_px_.x() + (p.x() - centre_world_.x()) * scale_,
          centre_px_.y() - (p.y() - centre_world_.y()) * scale_};
}

Eigen::Vector2d SceneRenderer::beam_pixel(std::size_t k, double s) const {
  const FrameState& f = run_.frames.at(k);
  return to_pixel(global_point(run_.model, f.kin, f.q, s, magnify_));
}

void SceneRenderer::draw_beam(ImDrawList* dl, const FrameState& f) const {
  const Model& m = run_.model;
  const double l = m.element_length;
  const int n = m.beam.elements;
  const double s_exit = m.beam.length - f.kin.L.q;  // material coordinate at the hub exit [m]
  const float w = beam_w_;
  std::vector<ImVec2> pts;
  auto P = [&](double s) { return iv(to_pixel(global_point(m, f.kin, f.q, s, magnify_))); };
  const int first_free_el = f.mesh.first_active;  // elements >= it have both nodes free

  // Frozen part: straight on the hub axis, one line.
  const int n_frozen = std::max(0, f.mesh.first_active - 1);
  if (n_frozen > 0) {
    pts = {P(0.0), P(n_frozen * l)};
    dl->AddPolyline(pts.data(), 2, im_col(palette::frozen), 0, w);
  }
  // Smooth curve: Hermite shape evaluated inside each element.
  const int segs = std::clamp(static_cast<int>(l * scale_ / 5.0), 6, 40);
  auto element_points = [&](double s0, double s1, int count) {
    pts.clear();
    for (int j = 0; j <= count; ++j) pts.push_back(P(s0 + (s1 - s0) * j / count));
  };
  if (f.mesh.transition >= 0) {
    const int i = f.mesh.transition;
    const double s0 = i * l, s1 = (i + 1) * l;
    const double se = std::clamp(s_exit, s0, s1);
    pts.clear();
    pts.push_back(P(s0));  // straight inside the hub
    for (int j = 0; j <= segs; ++j) pts.push_back(P(se + (s1 - se) * j / segs));
    dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), im_col(palette::transition_outline), 0, w + 3.0f);
    dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), im_col(palette::transition), 0, w);
  }
  for (int i = std::max(first_free_el, 0); i < n; ++i) {
    element_points(i * l, (i + 1) * l, segs);
    dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), im_col(i % 2 ? palette::free_b : palette::free_a), 0, w);
  }
  // Nodes as dots.
  const float r = std::max(1.5f, 0.62f * w);
  for (int j = 0; j <= n; ++j) {
    const bool frozen = j < f.mesh.first_active;
    dl->AddCircleFilled(P(j * l), r, im_col(frozen ? palette::node_frozen : palette::node_free), 12);
  }
}

// Frame g as a faint outline: arm, hub sleeve, beam, tip.
void SceneRenderer::draw_ghost(ImDrawList* dl, std::size_t g) const {
  const Model& m = run_.model;
  const FrameState& f = run_.frames.at(g);
  const int alpha = 120;
  if (show_shoulder_)
    dl->AddLine(iv(to_pixel(Eigen::Vector2d::Zero())), iv(to_pixel(f.kin.o)), im_col(palette::arm, alpha), 3.2f * beam_w_);
  dl->AddLine(iv(to_pixel(f.kin.o)), iv(to_pixel(f.kin.o + m.hub.length * f.kin.e1)), im_col(palette::hub, alpha),
              3.2f * beam_w_);
  const int segs = 8 * m.beam.elements;
  std::vector<ImVec2> pts;
  for (int j = 0; j <= segs; ++j) pts.push_back(iv(beam_pixel(g, m.beam.length * j / segs)));
  dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), im_col(palette::free_a, alpha), 0, beam_w_);
  if (m.beam.end_mass > 0.0) dl->AddCircleFilled(pts.back(), 2.4f * beam_w_, im_col(palette::end_mass, alpha), 28);
}

void SceneRenderer::draw(Canvas& canvas, std::size_t k, Image& out) const {
  begin_frame(canvas);
  compose(canvas, k);
  canvas.end(out);
}

void SceneRenderer::begin_frame(Canvas& canvas) const {
  const float panel_rect[4] = {0.0f, 0.0f, panel_w_, static_cast<float>(height_)};
  canvas.begin(palette::background, opt_.overlay ? panel_rect : nullptr, palette::panel);
}

void SceneRenderer::compose(Canvas& canvas, std::size_t k) const {
  const Model& m = run_.model;
  const FrameState& f = run_.frames.at(k);
  ImDrawList* dl = ImGui::GetBackgroundDrawList();
  const float w = beam_w_;

  // Tip trace up to now (under everything).
  if (opt_.trace && k > 0) {
    std::vector<ImVec2> tr(k + 1);
    for (std::size_t j = 0; j <= k; ++j) tr[j] = ImVec2(tip_px_[j].x(), tip_px_[j].y());
    dl->AddPolyline(tr.data(), static_cast<int>(tr.size()), im_col(palette::trace, palette::trace_alpha), 0, std::max(1.0f, 0.35f * w));
  }
  for (std::size_t g : opt_.ghosts)
    if (g != k) draw_ghost(dl, g);
  const ImVec2 ground = iv(to_pixel(Eigen::Vector2d::Zero()));
  const ImVec2 elbow = iv(to_pixel(f.kin.o));
  if (show_shoulder_) dl->AddLine(ground, elbow, im_col(palette::arm), 3.2f * w);

  draw_beam(dl, f);

  // Hub: a sleeve of length L_h around the beam, from the hub-frame origin to the exit.
  {
    const Eigen::Vector2d a = to_pixel(f.kin.o), b = to_pixel(f.kin.o + m.hub.length * f.kin.e1);
    Eigen::Vector2d d = b - a;
    const double len = d.norm();
    d = len > 0 ? Eigen::Vector2d(d / len) : Eigen::Vector2d(1, 0);
    const Eigen::Vector2d nrm(-d.y(), d.x());
    const double h = 1.6 * w;
    const ImVec2 c[4] = {iv(a + h * nrm), iv(b + h * nrm), iv(b - h * nrm), iv(a - h * nrm)};
    dl->AddQuadFilled(c[0], c[1], c[2], c[3], im_col(palette::hub, 95));
    dl->AddPolyline(c, 4, im_col(palette::hub), ImDrawFlags_Closed, std::max(1.0f, 0.4f * w));
  }
  // Joints: ground (with a hatched base) and elbow.
  if (show_shoulder_ || show_pivot_) {
    const float R = 1.5f * w;
    dl->AddTriangleFilled(ground, ImVec2(ground.x - 2.2f * R, ground.y + 2.6f * R),
                          ImVec2(ground.x + 2.2f * R, ground.y + 2.6f * R), im_col(palette::arm, 150));
    dl->AddCircleFilled(ground, R, im_col(palette::hub), 20);
    dl->AddCircleFilled(ground, 0.45f * R, im_col(palette::background), 12);
  }
  if (show_shoulder_) {
    dl->AddCircleFilled(elbow, 1.3f * w, im_col(palette::hub), 20);
    dl->AddCircleFilled(elbow, 0.5f * w, im_col(palette::background), 12);
  }
  if (m.beam.end_mass > 0.0) {
    const Eigen::Vector2f& tp = tip_px_[k];
    dl->AddCircleFilled(ImVec2(tp.x(), tp.y()), 2.4f * w, im_col(palette::end_mass), 28);
  }

  if (opt_.annotate) opt_.annotate(dl, *this, k);
  if (opt_.overlay) {
    draw_overlay(canvas, k);
  } else {
    // The magnification stays on screen even without the panel.
    ImFont* font = canvas.body_font();
    char buf[160];
    const int len = std::snprintf(buf, sizeof buf, "t = %.3f s", f.t);
    if (opt_.tile_status) {
      if (f.mesh.transition >= 0)
        std::snprintf(buf + len, sizeof buf - len, "   L = %.3f m   transition element %d (%.3f m free)", f.kin.L.q,
                      f.mesh.transition + 1, f.mesh.transition_free);
      else
        std::snprintf(buf + len, sizeof buf - len, "   L = %.3f m   no transition element", f.kin.L.q);
    }
    const float fs = canvas.font_px();
    if (opt_.tile_label) dl->AddText(font, fs, ImVec2(0.5f * fs, 0.4f * fs), IM_COL32(230, 230, 230, 255), buf);
    const ImVec2 sz = font->CalcTextSizeA(fs, 1e9f, 0.0f, mag_text_.c_str());
    dl->AddText(font, fs, ImVec2(width_ - sz.x - 0.5f * fs, height_ - sz.y - 0.4f * fs),
                IM_COL32(200, 200, 200, 255), mag_text_.c_str());
  }
}

void SceneRenderer::draw_overlay(Canvas& canvas, std::size_t k) const {
  const float fs = canvas.font_px();
  ImGui::SetNextWindowPos(ImVec2(0, 0));
  ImGui::SetNextWindowSize(ImVec2(panel_w_, static_cast<float>(height_)));
  ImGui::PushStyleVar(ImGuiStyleVar_WindowRounding, 0.0f);
  ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(0.6f * fs, 0.5f * fs));
  ImGui::PushStyleVar(ImGuiStyleVar_ItemSpacing, ImVec2(0.4f * fs, 0.22f * fs));
  // Transparent: the panel colour was cleared in by Canvas::begin.
  ImGui::PushStyleColor(ImGuiCol_WindowBg, IM_COL32(0, 0, 0, 0));
  ImGui::PushStyleColor(ImGuiCol_Border, IM_COL32(0, 0, 0, 0));
  const ImGuiWindowFlags flags = ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove |
                                 ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoInputs |
                                 ImGuiWindowFlags_NoFocusOnAppearing | ImGuiWindowFlags_NoNav;
  ImGui::Begin("##slidelink_panel", nullptr, flags);
  // What does not change from frame to frame is marked static: Canvas draws
  // it once and copies its pixels in after that (docs/performance.md).
  ImDrawList* wl = ImGui::GetWindowDrawList();
  panel_status(canvas, k);
  Canvas::static_begin(wl);
  ImGui::Separator();
  panel_legend(k);
  ImGui::Separator();
  Canvas::static_end(wl);
  panel_tip_chart(fs, k);
  ImGui::End();
  ImGui::PopStyleColor(2);
  ImGui::PopStyleVar(3);
}

// Title and the state of frame k.
void SceneRenderer::panel_status(Canvas& canvas, std::size_t k) const {
  const Model& m = run_.model;
  const FrameState& f = run_.frames[k];
  ImDrawList* wl = ImGui::GetWindowDrawList();
  Canvas::static_begin(wl);
  ImGui::PushFont(canvas.title_font());
  ImGui::TextUnformatted(title_.c_str());
  ImGui::PopFont();
  if (!subtitle_.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, IM_COL32(170, 176, 188, 255));
    ImGui::TextWrapped("%s", subtitle_.c_str());
    ImGui::PopStyleColor();
  }
  ImGui::Separator();
  Canvas::static_end(wl);
  ImGui::Text("t = %.3f s  / %.2f s", f.t, m.duration);
  ImGui::Text("free length L = %.4f m", f.kin.L.q);
  ImGui::Text("tip deflection = %+.3f mm", tip_mm_[k]);
  if (f.mesh.transition >= 0)
    ImGui::Text("transition element %d, free %.4f m", f.mesh.transition + 1, f.mesh.transition_free);
  else
    ImGui::TextUnformatted("transition element: none");
  ImGui::Text("\u03b8\u2081 = %.2f\u00b0   \u03b8\u2082 = %.2f\u00b0", f.kin.theta1.q * 180.0 / M_PI,
              f.kin.theta2.q * 180.0 / M_PI);
  if (!std::isnan(f.joints.torque1)) {  // inverse dynamics: what the joints exert
    ImGui::Text("\u03c4\u2081 = %+.2f N m   \u03c4\u2082 = %+.2f N m", f.joints.torque1, f.joints.torque2);
    ImGui::Text("slide force = %+.2f N", f.joints.slide_force);
  }
  Canvas::static_begin(wl);
  ImGui::TextUnformatted(mag_text_.c_str());
  ImGui::Text("%d elements, %s formulation", m.beam.elements, to_string(m.formulation));
  Canvas::static_end(wl);
}

// Legend: only what this case has.
void SceneRenderer::panel_legend(std::size_t k) const {
  const Model& m = run_.model;
  ImDrawList* wl = ImGui::GetWindowDrawList();
  auto swatch = [&](Rgba c, const char* label, bool dot = false) {
    const ImVec2 p = ImGui::GetCursorScreenPos();
    const float h = ImGui::GetTextLineHeight();
    if (dot)
      wl->AddCircleFilled(ImVec2(p.x + 0.5f * h, p.y + 0.5f * h), 0.3f * h, im_col(c), 12);
    else
      wl->AddRectFilled(ImVec2(p.x, p.y + 0.3f * h), ImVec2(p.x + h, p.y + 0.7f * h), im_col(c));
    ImGui::Dummy(ImVec2(h, h));
    ImGui::SameLine();
    ImGui::TextUnformatted(label);
  };
  if (m.beam.elements > 1 || run_.frames[k].mesh.first_active > 1) swatch(palette::frozen, "frozen (inside the hub)");
  swatch(palette::transition, "transition element");
  swatch(palette::free_a, "free elements");
  swatch(palette::node_free, "nodes", true);
  swatch(palette::hub, "hub sleeve");
  if (m.beam.end_mass > 0.0) swatch(palette::end_mass, "end mass", true);
  if (opt_.trace) swatch(palette::trace, "tip path");
}

// Strip chart of the tip deflection up to frame k, on the whole run's axes.
void SceneRenderer::panel_tip_chart(float fs, std::size_t k) const {
  const double duration = run_.model.duration;
  ImDrawList* wl = ImGui::GetWindowDrawList();
  Canvas::static_begin(wl);
  ImGui::TextUnformatted("tip deflection [mm]");
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  const float cw = ImGui::GetContentRegionAvail().x;
  const float ch = std::max(2.0f * fs, std::min(ImGui::GetContentRegionAvail().y - 1.6f * fs, 12.0f * fs));
  const ImVec2 p1(p0.x + cw, p0.y + ch);
  wl->AddRect(p0, p1, IM_COL32(90, 96, 108, 255));
  const double T = std::max(duration, 1e-9);
  auto px = [&](std::size_t j) {
    const float x = p0.x + cw * static_cast<float>(run_.frames[j].t / T);
    const float y = p1.y - ch * (tip_mm_[j] - tip_mm_lo_) / (tip_mm_hi_ - tip_mm_lo_);
    return ImVec2(x, y);
  };
  const float y0 = p1.y - ch * (0.0f - tip_mm_lo_) / (tip_mm_hi_ - tip_mm_lo_);
  wl->AddLine(ImVec2(p0.x, y0), ImVec2(p1.x, y0), IM_COL32(90, 96, 108, 255));
  Canvas::static_end(wl);
  // The curve, its dot and the range labels drawn over them: every frame.
  std::vector<ImVec2> curve(k + 1);
  for (std::size_t j = 0; j <= k; ++j) curve[j] = px(j);
  if (k > 0) wl->AddPolyline(curve.data(), static_cast<int>(curve.size()), im_col(palette::trace), 0, 1.5f);
  wl->AddCircleFilled(curve.back(), 0.2f * fs, im_col(palette::transition), 10);
  char lab[32];
  std::snprintf(lab, sizeof lab, "%+.2f", tip_mm_hi_);
  wl->AddText(ImVec2(p0.x + 3, p0.y + 1), IM_COL32(150, 156, 168, 255), lab);
  std::snprintf(lab, sizeof lab, "%+.2f", tip_mm_lo_);
  wl->AddText(ImVec2(p0.x + 3, p1.y - fs - 1), IM_COL32(150, 156, 168, 255), lab);
  ImGui::Dummy(ImVec2(cw, ch));
  Canvas::static_begin(wl);
  ImGui::Text("0 .. %.2f s", duration);
  Canvas::static_end(wl);
}

}  // namespace slidelink::render
