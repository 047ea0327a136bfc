#include "serve/panel.hpp"

#include <imgui.h>
#include <imgui_internal.h>  // the text of the field being edited (GetInputTextState)

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "core/integrator.hpp"
#include "core/model.hpp"

namespace slidelink::serve {

namespace {

using nlohmann::json;
using Ptr = json::json_pointer;

const ImVec4 kErrorColour(1.0f, 0.45f, 0.42f, 1.0f);
const ImVec4 kDimColour(0.62f, 0.65f, 0.72f, 1.0f);
constexpr std::size_t kRecordsListed = 3;  // recordings named in the panel's footer (all are in the page's bar)

double number_at(const json& j, const std::string& ptr, double fallback) {
  const Ptr p(ptr);
  return j.contains(p) && j[p].is_number() ? j[p].get<double>() : fallback;
}
std::string string_at(const json& j, const std::string& ptr, const std::string& fallback) {
  const Ptr p(ptr);
  return j.contains(p) && j[p].is_string() ? j[p].get<std::string>() : fallback;
}
void erase_at(json& j, const std::string& parent, const std::string& key) {
  const Ptr p(parent);
  if (j.contains(p) && j[p].is_object()) j[p].erase(key);
}

// The editing widgets of one panel frame: an edit commits (reruns) once its
// widget lets go, so a typed value reruns on Enter or when focus leaves, a
// +/- step or a choice at once, and a slider on release.
struct Editor {
  PanelState& s;
  PanelActions& act;

  // An edit's first change: the value it started from, to go back to when it is refused.
  void begin_edit(const std::string& key, bool changed) {
    if (!changed || s.pending.count(key)) return;
    s.pending.insert(key);
    const Ptr p(key);
    s.before[key] = s.draft.contains(p) ? s.draft[p] : json();
  }
  void commit_if(const std::string& key, bool changed) {
    begin_edit(key, changed);
    if (s.pending.count(key) && !ImGui::IsItemActive()) {
      s.pending.erase(key);
      json old = std::move(s.before[key]);
      s.before.erase(key);
      if (s.invalid.erase(key)) {  // "1e999": the last finite prefix (1e+99) is not what was typed
        std::string dotted = key.substr(1);
        std::replace(dotted.begin(), dotted.end(), '/', '.');
        s.input_error = dotted + ": the number typed is beyond a double (not run)";
        const Ptr p(key);
        if (!old.is_null()) s.draft[p] = old;
        else if (s.draft.contains(p.parent_pointer())) s.draft[p.parent_pointer()].erase(p.back());
        return;
      }
      s.input_error.clear();
      act.rerun = true;
    }
  }
  // A number of the draft at JSON pointer `ptr` (shown as `fallback` when absent).
  void number(const char* label, const std::string& ptr, double fallback, const char* fmt, double step = 0.0) {
    double v = number_at(s.draft, ptr, fallback);
    ImGui::SetNextItemWidth(-ImGui::GetFontSize() * 7.5f);
    const bool changed = ImGui::InputDouble(label, &v, step, 10 * step, fmt);
    // The text as typed, while it is typed: ImGui keeps the last value that parsed ("1e99" of "1e999").
    bool overflow = false;
    if (ImGui::IsItemActive()) {
      if (const ImGuiInputTextState* t = ImGui::GetInputTextState(ImGui::GetItemID())) {
        char buf[96];
        ImTextStrToUtf8(buf, sizeof buf, t->TextW.Data, t->TextW.Data + t->CurLenW);
        overflow = buf[0] && std::isinf(std::strtod(buf, nullptr));
        if (overflow) s.invalid.insert(ptr);
        else if (changed) s.invalid.erase(ptr);
      }
    }
    begin_edit(ptr, changed || overflow);
    if (changed && std::isfinite(v) && !s.invalid.count(ptr)) s.draft[Ptr(ptr)] = v;
    commit_if(ptr, changed || overflow);
  }
  void integer(const char* label, const std::string& ptr, int fallback) {
    const double d = number_at(s.draft, ptr, fallback);
    int v = std::abs(d) < 1e9 ? static_cast<int>(d) : fallback;
    ImGui::SetNextItemWidth(-ImGui::GetFontSize() * 7.5f);
    const bool changed = ImGui::InputInt(label, &v, 1, 4);
    begin_edit(ptr, changed);
    if (changed) s.draft[Ptr(ptr)] = v;
    commit_if(ptr, changed);
  }
  // A choice among `names`; index 0 is "default" (the key removed) when `with_default`.
  void choice(const char* label, const std::string& parent, const std::string& key, const std::vector<std::string>& names,
              bool with_default, const std::string& fallback) {
    const std::string ptr = parent + "/" + key;
    const std::string cur = string_at(s.draft, ptr, with_default ? names[0] : fallback);
    ImGui::SetNextItemWidth(-ImGui::GetFontSize() * 7.5f);
    if (ImGui::BeginCombo(label, cur.c_str())) {
      for (std::size_t i = 0; i < names.size(); ++i) {
        if (ImGui::Selectable(names[i].c_str(), names[i] == cur) && names[i] != cur) {
          if (with_default && i == 0)
            erase_at(s.draft, parent, key);
          else
            s.draft[Ptr(ptr)] = names[i];
          act.rerun = true;
        }
      }
      ImGui::EndCombo();
    }
  }
  // One joint's motion: hold, constant rate or a cycloidal move.
  void joint(const char* key, const char* unit) {
    const std::string ptr = std::string("/joints/") + key;
    const Ptr p(ptr);
    if (!s.draft.contains(p)) s.draft[p] = json{{"profile", "hold"}, {"start", 0.0}};  // what the loader assumes
    const std::string kind = string_at(s.draft, ptr + "/profile", "hold");
    ImGui::PushID(key);
    if (kind != "hold" && kind != "constant_rate" && kind != "cycloidal") {
      ImGui::TextColored(kDimColour, "%s: %s-driven (edit the case file)", key, kind.c_str());
      ImGui::PopID();
      return;
    }
    static const char* const kinds[] = {"hold", "constant_rate", "cycloidal"};
    const int k = kind == "hold" ? 0 : kind == "constant_rate" ? 1 : 2;
    ImGui::SetNextItemWidth(-ImGui::GetFontSize() * 7.5f);
    int sel = k;
    char label[48];
    std::snprintf(label, sizeof label, "%s##profile", key);
    if (ImGui::Combo(label, &sel, kinds, 3) && sel != k) {
      const json& old = s.draft[p];
      json n = {{"profile", kinds[sel]}, {"start", old.value("start", 0.0)}};
      if (sel == 1) n["rate"] = old.value("rate", 0.0);
      if (sel == 2) {
        n["delta"] = old.value("delta", 0.0);
        n["time"] = old.value("time", number_at(s.draft, "/duration", 1.0));
        n["begin"] = old.value("begin", 0.0);
      }
      s.draft[p] = n;
      act.rerun = true;
    }
    const double step = 0.0;
    char l1[64];
    std::snprintf(l1, sizeof l1, "start [%s]", unit);
    number(l1, ptr + "/start", 0.0, "%.6g", step);
    if (kind == "constant_rate") {
      std::snprintf(l1, sizeof l1, "rate [%s/s]", unit);
      number(l1, ptr + "/rate", 0.0, "%.6g", step);
    } else if (kind == "cycloidal") {
      std::snprintf(l1, sizeof l1, "delta [%s]", unit);
      number(l1, ptr + "/delta", 0.0, "%.6g", step);
      number("time [s]", ptr + "/time", 1.0, "%.6g", step);
      number("begin [s]", ptr + "/begin", 0.0, "%.6g", step);
    }
    ImGui::PopID();
  }
};

std::vector<std::string> method_names() {
  std::vector<std::string> v{"default"};
  for (const auto& m : kMethodNames)
    if (has_integrator(m.value)) v.emplace_back(m.name);
  return v;
}

void heading(const char* text) {
  ImGui::Spacing();
  ImGui::TextColored(kDimColour, "%s", text);
  ImGui::Separator();
}

// Leaves of a case by dotted key, for describe_edit.
void leaves(const json& j, const std::string& at, std::map<std::string, json>& out) {
  if (j.is_object()) {
    for (const auto& [k, v] : j.items())
      if (!(at.empty() && (k == "description" || k == "name"))) leaves(v, at.empty() ? k : at + "." + k, out);
  } else {
    out[at] = j;
  }
}

std::string value_text(const json& v) {
  if (v.is_number_float()) {
    char b[32];
    std::snprintf(b, sizeof b, "%.6g", v.get<double>());
    return b;
  }
  return v.is_string() ? v.get<std::string>() : v.dump();
}

}  // namespace

std::string describe_edit(const json& original, const json& edited) {
  std::map<std::string, json> a, b;
  leaves(original, "", a);
  leaves(edited, "", b);
  std::vector<std::string> changes;
  for (const auto& [k, v] : b) {
    const auto it = a.find(k);
    if (it == a.end()) changes.push_back(k + " = " + value_text(v));
    else if (it->second != v) changes.push_back(k + " " + value_text(it->second) + " -> " + value_text(v));
  }
  for (const auto& [k, v] : a)
    if (!b.count(k)) changes.push_back(k + " back to its default");
  const std::string was = original.value("description", std::string());
  if (changes.empty()) return was;
  std::string d = "Edited: ";
  for (std::size_t i = 0; i < changes.size() && i < 4; ++i) d += (i ? ", " : "") + changes[i];
  if (changes.size() > 4) d += ", and " + std::to_string(changes.size() - 4) + " more";
  return was.empty() ? d : d + " (from: " + was + ")";
}

std::string time_label(const render::RunRecord& r, double t) {
  const double k = std::clamp(std::round(t / r.interval), 0.0, static_cast<double>(r.frames.size() - 1));
  char b[48];
  std::snprintf(b, sizeof b, "t = %.3f s", r.frames[static_cast<std::size_t>(k)].t);
  return b;
}

float panel_width(int frame_width) {
  const float w = static_cast<float>(frame_width);
  return std::min(std::clamp(0.30f * w, 240.0f, 440.0f), 0.45f * w);
}

PanelActions draw_panel(PanelState& s, const PanelView& v, Layout& layout) {
  PanelActions act;
  Editor ed{s, act};
  const float w = panel_width(v.width);
  ImGui::SetNextWindowPos(ImVec2(static_cast<float>(v.width) - w, 0.0f));
  ImGui::SetNextWindowSize(ImVec2(w, static_cast<float>(v.height)));
  ImGui::PushStyleVar(ImGuiStyleVar_WindowRounding, 0.0f);
  ImGui::Begin("##slidelink_controls", nullptr,
               ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                   ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoTitleBar);
  auto mark = [&](const char* name) {
    const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
    layout[name] = {a.x, a.y, b.x, b.y};
  };
  const RunOutcome* shown = v.shown && v.shown->record ? v.shown : nullptr;
  const double T = shown ? shown->record->model.duration : 0.0;

  // Record sits in a footer of its own below the scrolling controls: an
  // error line or an opened tree pushed it off a short window (issue 33).
  const ImGuiStyle& st = ImGui::GetStyle();
  const float line = ImGui::GetTextLineHeightWithSpacing(), frame = ImGui::GetFrameHeightWithSpacing();
  const int listed = static_cast<int>(std::min<std::size_t>(v.records.size(), kRecordsListed));
  float footer = 2 * st.ItemSpacing.y + line + st.ItemSpacing.y + frame;  // heading, separator, button
  if (v.recording) footer += frame;
  const float wrap = ImGui::GetContentRegionAvail().x;
  if (!v.record_error.empty()) footer += ImGui::CalcTextSize(v.record_error.c_str(), nullptr, false, wrap).y + st.ItemSpacing.y;
  const std::string saved = "saved in " + v.out_dir + "; download in the bar below";
  if (listed) {
    footer += ImGui::CalcTextSize(saved.c_str(), nullptr, false, wrap).y + st.ItemSpacing.y;
    footer += line * static_cast<float>(listed + (v.records.size() > kRecordsListed ? 1 : 0));
  }
  ImGui::BeginChild("##controls", ImVec2(0, -footer), false);

  // The run: progress while a rerun goes, the loader's or solver's message when it failed.
  if (v.running) {
    char txt[64];
    // Time left from the pace so far (the solver's steps are about even over a run).
    const double left = v.progress > 0.02 ? v.run_elapsed_s * (1.0 - v.progress) / v.progress : -1.0;
    if (left < 0)
      std::snprintf(txt, sizeof txt, "rerunning %.0f%%", 100.0 * v.progress);
    else if (left < 90)
      std::snprintf(txt, sizeof txt, "rerunning %.0f%%, %.0f s left", 100.0 * v.progress, left);
    else
      std::snprintf(txt, sizeof txt, "rerunning %.0f%%, %.0f min left", 100.0 * v.progress, left / 60.0);
    ImGui::SetNextItemWidth(-ImGui::GetFontSize() * 4.5f);
    ImGui::ProgressBar(static_cast<float>(v.progress), ImVec2(-ImGui::GetFontSize() * 4.5f, 0), txt);
    mark("progress");
    ImGui::SameLine();
    if (ImGui::Button("Cancel", ImVec2(-FLT_MIN, 0))) act.cancel = true;
    mark("cancel");
  } else if (shown) {
    ImGui::TextColored(kDimColour, "run %llu: %zu samples in %.0f ms", static_cast<unsigned long long>(shown->gen),
                       shown->record->frames.size(), shown->wall_ms);
  } else {
    ImGui::TextColored(kDimColour, "no run yet");
  }
  mark("run_status");
  const std::string& error = !s.input_error.empty() ? s.input_error : v.error;
  if (!error.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, kErrorColour);
    ImGui::TextWrapped("%s", error.c_str());
    ImGui::PopStyleColor();
    mark("error");
  }

  heading("Playback");
  if (ImGui::Button(s.playing ? "Pause" : "Play", ImVec2(4.5f * ImGui::GetFontSize(), 0))) {
    s.playing = !s.playing;
    if (s.playing && s.t >= T) s.t = 0.0;
  }
  mark("play");
  ImGui::SameLine();
  if (ImGui::Button("|<")) s.t = 0.0;
  ImGui::SameLine();
  ImGui::Checkbox("loop", &s.loop);
  float tf = static_cast<float>(s.t);
  const std::string tfmt = shown ? time_label(*shown->record, s.t) : "t = %.3f s";
  ImGui::SetNextItemWidth(-FLT_MIN);
  if (ImGui::SliderFloat("##time", &tf, 0.0f, static_cast<float>(std::max(T, 1e-9)), tfmt.c_str())) s.t = tf;
  s.scrubbing = ImGui::IsItemActive();
  mark("time");
  ImGui::SetNextItemWidth(-ImGui::GetFontSize() * 7.5f);
  ImGui::SliderFloat("speed", &s.speed, 0.05f, 4.0f, "%.2fx", ImGuiSliderFlags_Logarithmic);
  mark("speed");

  heading("View");
  if (ImGui::Checkbox("automatic magnification", &s.auto_magnify)) {
    if (!s.auto_magnify) s.magnify = static_cast<float>(v.scene_magnify);
    act.rescene = true;
  }
  if (s.auto_magnify) {
    ImGui::Text("deflection x%g", v.scene_magnify);
  } else {
    ImGui::SetNextItemWidth(-ImGui::GetFontSize() * 7.5f);
    if (ImGui::SliderFloat("magnification", &s.magnify, 1.0f, 1e5f, "x%.0f", ImGuiSliderFlags_Logarithmic))
      act.rescene = true;
    mark("magnification");
  }
  if (ImGui::Checkbox("tip path", &s.trace)) act.rescene = true;

  heading("Case (an edit reruns it)");
  ed.choice("formulation", "", "formulation", {"paper", "consistent"}, false, "consistent");
  ed.choice("transition", "/beam", "transition_element", {"default", "full_length", "free_segment"}, true, "");
  ed.integer("elements n", "/beam/elements", 4);
  mark("elements");
  ed.number("end mass [kg]", "/beam/end_mass", 0.0, "%.6g", 0.1);
  mark("end_mass");
  ed.number("duration [s]", "/duration", 1.0, "%.6g");
  if (ImGui::TreeNodeEx("joint motions", ImGuiTreeNodeFlags_DefaultOpen)) {
    ed.joint("slide", "m");
    ed.joint("theta1", "rad");
    ed.joint("theta2", "rad");
    ImGui::TreePop();
  }
  const bool solver_open = ImGui::TreeNode("solver");
  mark("solver");  // the browser test opens it to scroll the panel by the wheel
  if (solver_open) {
    static const std::vector<std::string> methods = method_names();
    ed.choice("method", "/solver", "method", methods, true, "");
    ed.number("dt [s]", "/solver/dt", 1e-3, "%.4g");
    ed.number("rtol", "/solver/rtol", 1e-6, "%.3g");
    ed.number("atol", "/solver/atol", 1e-9, "%.3g");
    ImGui::TreePop();
  }
  if (ImGui::Button("Rerun")) act.rerun = true;
  mark("rerun");

  if (shown && ImGui::TreeNode("joint torques and slide force")) {  // the tip deflection's chart is on the left
    const ImVec2 size(-FLT_MIN, 3.0f * ImGui::GetFontSize());
    const int n = static_cast<int>(shown->torque1.size());
    if (n > 0 && !std::isnan(shown->torque1[0])) {
      ImGui::TextUnformatted("torque1 [N m]");
      ImGui::PlotLines("##torque1", shown->torque1.data(), n, 0, nullptr, FLT_MAX, FLT_MAX, size);
      ImGui::TextUnformatted("torque2 [N m]");
      ImGui::PlotLines("##torque2", shown->torque2.data(), n, 0, nullptr, FLT_MAX, FLT_MAX, size);
      ImGui::TextUnformatted("slide force [N]");
      ImGui::PlotLines("##slide_force", shown->slide_force.data(), n, 0, nullptr, FLT_MAX, FLT_MAX, size);
    } else {
      ImGui::TextUnformatted("(not computed for this run)");
    }
    ImGui::TreePop();
  }

  ImGui::EndChild();

  heading("Record");
  ImGui::BeginDisabled(!shown || v.recording);
  if (ImGui::Button("Record CSV, MP4 and case")) act.record = true;
  mark("record");
  ImGui::EndDisabled();
  if (v.recording) ImGui::ProgressBar(static_cast<float>(v.record_progress), ImVec2(-FLT_MIN, 0), "recording");
  if (!v.record_error.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, kErrorColour);
    ImGui::TextWrapped("%s", v.record_error.c_str());
    ImGui::PopStyleColor();
  }
  if (!v.records.empty()) {
    // Newest first, a few of them: every one is in the page's bar below the picture.
    ImGui::PushTextWrapPos(0.0f);
    ImGui::TextColored(kDimColour, "%s", saved.c_str());
    ImGui::PopTextWrapPos();
    for (int i = 0; i < listed; ++i) ImGui::BulletText("%s .csv .mp4 .json", v.records[v.records.size() - 1 - static_cast<std::size_t>(i)].c_str());
    if (v.records.size() > kRecordsListed) ImGui::TextColored(kDimColour, "and %zu before", v.records.size() - kRecordsListed);
    mark("records");
  }
  ImGui::End();
  ImGui::PopStyleVar();
  return act;
}

}  // namespace slidelink::serve
