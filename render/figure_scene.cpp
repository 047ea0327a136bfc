#include "render/figure_scene.hpp"

#include <imgui.h>

#include "render/scene.hpp"

namespace slidelink::render {

namespace {

// A label at `at + off` with a leader line from `at`, on a dark box [px].
void label(ImDrawList* dl, const Eigen::Vector2d& at, ImVec2 off, const std::string& text) {
  ImFont* font = ImGui::GetFont();
  const float fs = ImGui::GetFontSize();
  const ImVec2 a(static_cast<float>(at.x()), static_cast<float>(at.y()));
  const ImVec2 sz = font->CalcTextSizeA(fs, 1e9f, 0, text.c_str());
  const ImVec2 disp = ImGui::GetIO().DisplaySize;
  ImVec2 p(a.x + off.x, a.y + off.y);
  // Kept inside the picture: mirrored to the other side of the anchor when it would leave it.
  if ((off.x >= 0 && p.x + sz.x > disp.x - 6) || (off.x < 0 && p.x - sz.x < 6)) off.x = -off.x, p.x = a.x + off.x;
  if (p.y - sz.y < 6 || p.y + sz.y > disp.y - 6) off.y = -off.y, p.y = a.y + off.y;
  const ImVec2 t0(off.x < 0 ? p.x - sz.x : p.x, p.y - 0.5f * sz.y);
  dl->AddLine(a, p, IM_COL32(235, 235, 235, 200), 1.2f);
  dl->AddCircleFilled(a, 2.5f, IM_COL32(235, 235, 235, 230), 10);
  dl->AddRectFilled(ImVec2(t0.x - 4, t0.y - 2), ImVec2(t0.x + sz.x + 4, t0.y + sz.y + 2), IM_COL32(22, 25, 31, 215), 3);
  dl->AddText(font, fs, t0, IM_COL32(240, 240, 240, 255), text.c_str());
}

void heading(ImDrawList* dl, const std::string& text, const std::string& sub) {
  ImFont* font = ImGui::GetFont();
  const float fs = ImGui::GetFontSize();
  dl->AddText(font, 1.2f * fs, ImVec2(0.6f * fs, 0.5f * fs), IM_COL32(240, 240, 240, 255), text.c_str());
  if (!sub.empty()) dl->AddText(font, fs, ImVec2(0.6f * fs, 1.9f * fs), IM_COL32(170, 176, 188, 255), sub.c_str());
}

}  // namespace

Image render_mechanism(const RunRecord& whole, std::size_t k, Canvas& canvas, const std::string& title,
                       const std::string& subtitle) {
  // The camera frames this one position, not the whole motion.
  const RunRecord run{whole.model, whole.interval, {whole.frames.at(k)}, whole.ok, whole.failure};
  SceneOptions so;
  so.overlay = false;
  so.trace = false;
  so.annotate = [&](ImDrawList* dl, const SceneRenderer& sc, std::size_t i) {
    const Model& m = run.model;
    const FrameState& f = run.frames[i];
    const Eigen::Vector2d ground = sc.to_pixel(Eigen::Vector2d::Zero()), elbow = sc.to_pixel(f.kin.o);
    const float len = 0.09f * static_cast<float>(canvas.height());
    const ImVec2 g(static_cast<float>(ground.x()), static_cast<float>(ground.y()));
    const ImU32 axis = IM_COL32(200, 200, 200, 230);
    dl->AddLine(g, ImVec2(g.x + len, g.y), axis, 1.5f);
    dl->AddLine(g, ImVec2(g.x, g.y - len), axis, 1.5f);
    dl->AddText(ImVec2(g.x + len + 3, g.y - 0.5f * ImGui::GetFontSize()), axis, "X");
    dl->AddText(ImVec2(g.x - 0.3f * ImGui::GetFontSize(), g.y - len - 1.2f * ImGui::GetFontSize()), axis, "Y");
    label(dl, ground, ImVec2(-40, 40), "base joint, \u03b8\u2081");
    label(dl, 0.5 * (ground + elbow), ImVec2(50, 40), "rigid shoulder");
    label(dl, elbow, ImVec2(60, 12), "revolute joint, \u03b8\u2082");
    label(dl, sc.to_pixel(f.kin.o + 0.5 * m.hub.length * f.kin.e1), ImVec2(-70, -40), "prismatic joint hub");
    label(dl, sc.beam_pixel(i, m.beam.length - 0.5 * f.kin.L.q), ImVec2(-90, 30), "flexible link, free length L(t)");
    if (m.beam.end_mass > 0) label(dl, sc.beam_pixel(i, m.beam.length), ImVec2(50, 14), "end mass");
    heading(dl, title, subtitle);
  };
  const SceneRenderer scene(run, canvas.width(), canvas.height(), so);
  Image img;
  scene.draw(canvas, 0, img);
  return img;
}

Image render_configuration(const RunRecord& run, Canvas& canvas, const std::string& title, const std::string& subtitle,
                           const std::string& start, const std::string& end) {
  SceneOptions so;
  so.overlay = false;
  so.trace = true;
  so.ghosts = {0};
  const std::size_t last = run.frames.size() - 1;
  so.annotate = [&](ImDrawList* dl, const SceneRenderer& sc, std::size_t) {
    label(dl, sc.beam_pixel(0, run.model.beam.length), ImVec2(40, -30), start);
    label(dl, sc.beam_pixel(last, run.model.beam.length), ImVec2(40, 30), end);
    heading(dl, title, subtitle);
  };
  const SceneRenderer scene(run, canvas.width(), canvas.height(), so);
  Image img;
  scene.draw(canvas, last, img);
  return img;
}

}  // namespace slidelink::render
