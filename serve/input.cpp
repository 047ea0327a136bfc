#include "serve/input.hpp"

#include <imgui.h>

#include <algorithm>
#include <cctype>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

namespace slidelink::serve {

namespace {

using nlohmann::json;

struct KeyName {
  const char* name;
  int key;
};
// KeyboardEvent.key -> ImGuiKey_*; letters only for the editing shortcuts (Ctrl+A, C, V, X, Y, Z).
constexpr KeyName kKeys[] = {
    {"Tab", ImGuiKey_Tab},         {"ArrowLeft", ImGuiKey_LeftArrow}, {"ArrowRight", ImGuiKey_RightArrow},
    {"ArrowUp", ImGuiKey_UpArrow}, {"ArrowDown", ImGuiKey_DownArrow}, {"PageUp", ImGuiKey_PageUp},
    {"PageDown", ImGuiKey_PageDown}, {"Home", ImGuiKey_Home},         {"End", ImGuiKey_End},
    {"Insert", ImGuiKey_Insert},   {"Delete", ImGuiKey_Delete},       {"Backspace", ImGuiKey_Backspace},
    {" ", ImGuiKey_Space},         {"Enter", ImGuiKey_Enter},         {"Escape", ImGuiKey_Escape},
    {"a", ImGuiKey_A},             {"c", ImGuiKey_C},                 {"v", ImGuiKey_V},
    {"x", ImGuiKey_X},             {"y", ImGuiKey_Y},                 {"z", ImGuiKey_Z},
};
static_assert(ImGuiKey_COUNT <= 32, "InputState::keys_ holds 32 keys");

// The checks of one event's fields: each returns false with `err` set.
struct Fields {
  const json& a;
  std::string& err;
  bool number(std::size_t i, double lo, double hi, double& out) const {
    if (i >= a.size() || !a[i].is_number()) return err = "field " + std::to_string(i) + " must be a number", false;
    out = a[i].get<double>();
    if (!std::isfinite(out) || out < lo || out > hi)
      return err = "field " + std::to_string(i) + " out of range", false;
    return true;
  }
  bool integer(std::size_t i, long lo, long hi, int& out) const {
    if (i >= a.size() || !a[i].is_number_integer())
      return err = "field " + std::to_string(i) + " must be an integer", false;
    const long v = a[i].get<long>();
    if (v < lo || v > hi) return err = "field " + std::to_string(i) + " out of range", false;
    out = static_cast<int>(v);
    return true;
  }
  bool optional_mods(std::size_t i, int& out) const {
    if (i >= a.size()) return true;
    return integer(i, 0, 15, out);
  }
};

bool parse_event(const json& a, InputEvent& e, std::string& err) {
  if (!a.is_array() || a.empty() || !a[0].is_string() || a.size() > 5)
    return err = "an event is [\"type\", fields...]", false;
  const std::string& type = a[0].get_ref<const std::string&>();
  const Fields f{a, err};
  double x = 0, y = 0;
  int i = 0;
  if (type == "m") {
    if (a.size() != 3 || !f.number(1, -1e5, 1e5, x) || !f.number(2, -1e5, 1e5, y)) return false;
    e.kind = EventKind::move, e.x = static_cast<float>(x), e.y = static_cast<float>(y);
  } else if (type == "b") {
    if (a.size() < 3 || !f.integer(1, 0, 4, e.code) || !f.integer(2, 0, 1, i) || !f.optional_mods(3, e.mods))
      return false;
    e.kind = EventKind::button, e.down = i == 1;
  } else if (type == "w") {
    if (a.size() != 3 || !f.number(1, -1e4, 1e4, x) || !f.number(2, -1e4, 1e4, y)) return false;
    e.kind = EventKind::wheel, e.x = static_cast<float>(x), e.y = static_cast<float>(y);
  } else if (type == "k") {
    if (a.size() < 3 || !a[1].is_string() || a[1].get_ref<const std::string&>().size() > 32)
      return err = "a key event is [\"k\", name, down, mods]", false;
    if (!f.integer(2, 0, 1, i) || !f.optional_mods(3, e.mods)) return false;
    e.kind = EventKind::key, e.code = key_index(a[1].get<std::string>()), e.down = i == 1;
  } else if (type == "t") {
    if (a.size() != 2 || !f.integer(1, 1, 0x10FFFF, e.code)) return false;
    if (e.code >= 0xD800 && e.code <= 0xDFFF) return err = "a surrogate is not a character", false;
    e.kind = EventKind::text;
  } else {
    return err = "unknown event type \"" + type.substr(0, 16) + "\"", false;
  }
  return true;
}

bool discrete(const InputEvent& e) {
  return e.kind == EventKind::button || (e.kind == EventKind::key && e.code >= 0) || e.kind == EventKind::text;
}

}  // namespace

int key_index(const std::string& name) {
  std::string n = name;
  if (n.size() == 1) n[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(n[0])));
  for (const KeyName& k : kKeys)
    if (n == k.name) return k.key;
  return -1;
}

bool valid_view(const std::string& id) {
  return id.size() <= 32 && std::all_of(id.begin(), id.end(), [](char c) {
           return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_';
         });
}

std::optional<InputBatch> parse_batch(const std::string& body, std::string& error) {
  if (body.size() > kMaxEventBytes) return error = "body larger than " + std::to_string(kMaxEventBytes) + " bytes", std::nullopt;
  const json j = json::parse(body, nullptr, false);
  if (j.is_discarded()) return error = "malformed JSON", std::nullopt;
  if (!j.is_object()) return error = "expected a JSON object", std::nullopt;
  InputBatch b;
  for (const auto& [key, v] : j.items()) {
    if (key == "seq") {
      if (!v.is_number_unsigned()) return error = "seq must be a non-negative integer", std::nullopt;
      b.seq = v.get<std::uint64_t>();
    } else if (key == "view") {
      if (!v.is_string() || !valid_view(v.get<std::string>()))
        return error = "view must be up to 32 of A-Z a-z 0-9 _ -", std::nullopt;
      b.view = v.get<std::string>();
    } else if (key == "size") {
      if (!v.is_array() || v.size() != 2 || !v[0].is_number_integer() || !v[1].is_number_integer())
        return error = "size must be [width, height] in pixels", std::nullopt;
      const long w = v[0].get<long>(), h = v[1].get<long>();
      if (w < 1 || h < 1 || w > 100000 || h > 100000) return error = "size out of range", std::nullopt;
      b.width = static_cast<int>(std::clamp<long>(w, kMinView, kMaxViewW));
      b.height = static_cast<int>(std::clamp<long>(h, kMinView, kMaxViewH));
    } else if (key == "ev") {
      if (!v.is_array()) return error = "ev must be an array of events", std::nullopt;
      if (v.size() > kMaxEvents) return error = "more than " + std::to_string(kMaxEvents) + " events", std::nullopt;
      b.events.reserve(v.size());
      for (std::size_t i = 0; i < v.size(); ++i) {
        InputEvent e;
        std::string err;
        if (!parse_event(v[i], e, err)) return error = "ev[" + std::to_string(i) + "]: " + err, std::nullopt;
        b.events.push_back(e);
      }
    } else {
      return error = "unknown key \"" + key.substr(0, 32) + "\"", std::nullopt;
    }
  }
  return b;
}

std::size_t InputState::take_frame(const std::vector<InputEvent>& ev, std::size_t pos) {
  const std::size_t n = ev.size();
  if (pos >= n) return n;
  if (!discrete(ev[pos])) {  // moves and wheel turns up to the next press, release or character
    for (; pos < n && !discrete(ev[pos]); ++pos) {
      const InputEvent& e = ev[pos];
      if (e.kind == EventKind::move) x_ = e.x, y_ = e.y;
      if (e.kind == EventKind::wheel) wheel_x_ += e.x, wheel_y_ += e.y;
      if (e.kind == EventKind::key && e.mods >= 0) mods_ = e.mods;  // a key ImGui does not use: its modifiers only
    }
    return pos;
  }
  const InputEvent& e = ev[pos];
  if (e.kind == EventKind::text) {  // a run of characters: ImGui takes them all in one frame
    for (; pos < n && ev[pos].kind == EventKind::text; ++pos) text_.push_back(static_cast<unsigned>(ev[pos].code));
    return pos;
  }
  if (e.mods >= 0) mods_ = e.mods;
  if (e.kind == EventKind::button) buttons_[e.code] = e.down;
  if (e.kind == EventKind::key) keys_[static_cast<std::size_t>(e.code)] = e.down;
  return pos + 1;
}

void InputState::apply(ImGuiIO& io, float dt) {
  io.DeltaTime = dt;
  io.MousePos = x_ >= 0.0f && y_ >= 0.0f ? ImVec2(x_, y_) : ImVec2(-FLT_MAX, -FLT_MAX);
  for (int b = 0; b < 5; ++b) io.MouseDown[b] = buttons_[b];
  io.MouseWheel = wheel_y_;
  io.MouseWheelH = wheel_x_;
  wheel_x_ = wheel_y_ = 0.0f;
  io.KeyCtrl = mods_ & 1;
  io.KeyShift = mods_ & 2;
  io.KeyAlt = mods_ & 4;
  io.KeySuper = mods_ & 8;
  for (int k = 0; k < ImGuiKey_COUNT; ++k) {
    io.KeyMap[k] = k;  // our key indices are ImGui's own
    io.KeysDown[k] = keys_[static_cast<std::size_t>(k)];
  }
  for (unsigned c : text_) io.AddInputCharacter(c);
  text_.clear();
}

bool InputState::any_button_down() const {
  return std::any_of(std::begin(buttons_), std::end(buttons_), [](bool b) { return b; });
}

}  // namespace slidelink::serve
