#pragma once
// The browser's input as the page sends it (POST /events), checked, and cut
// into ImGui frames. ImGui 1.86 reads the mouse and the keys as one state per
// frame, so a press and its release (or a drag's last move and the release)
// must land in different frames, in the order the browser saw them.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

struct ImGuiIO;

namespace slidelink::serve {

// Limits on what one request may carry (larger bodies get 413, malformed 400).
inline constexpr std::size_t kMaxEventBytes = 64 * 1024;
inline constexpr std::size_t kMaxEvents = 2000;
// The frame size the server renders: the page's view, within these bounds. [px]
inline constexpr int kMinView = 64, kMaxViewW = 1920, kMaxViewH = 1080;

enum class EventKind : std::uint8_t { move, button, wheel, key, text };

struct InputEvent {
  EventKind kind = EventKind::move;
  float x = 0.0f, y = 0.0f;  // move: frame pixels (negative: outside); wheel: horizontal, vertical [lines]
  int code = 0;              // button 0..4; key: ImGuiKey_* (-1: not one ImGui uses); text: code point
  bool down = false;         // button, key
  int mods = -1;             // button, key: ctrl 1 | shift 2 | alt 4 | super 8; -1: unchanged
};

struct InputBatch {
  std::uint64_t seq = 0;       // the page's number of its last event in this batch
  std::string view;            // the page's view ("": a client that names none)
  int width = 0, height = 0;   // the page's view size, clamped to the bounds above; 0: not sent
  std::int64_t recv_us = 0;    // when the server took it (system clock, us since the epoch: X-Trace)
  std::vector<InputEvent> events;
};

// A view's id: up to 32 of [A-Za-z0-9_-].
bool valid_view(const std::string& id);

// {"seq": N, "view": "ID", "size": [w, h], "ev": [["m", x, y], ["b", button, down, mods],
// ["w", dx, dy], ["k", "KeyName", down, mods], ["t", codepoint], ...]}, every
// part optional. Malformed: nullopt and `error` says what.
std::optional<InputBatch> parse_batch(const std::string& body, std::string& error);

// ImGuiKey_* for a KeyboardEvent.key name ("Enter", "ArrowLeft", "a"...); -1 for keys ImGui does not use.
int key_index(const std::string& name);

// The mouse and keys as ImGui sees them, advanced one frame at a time.
class InputState {
 public:
  // Applies events[pos..] that fit in one frame (a run of moves and wheel
  // turns, or one press or release, or a run of typed characters); returns
  // the index of the first event left for the next frame.
  std::size_t take_frame(const std::vector<InputEvent>& events, std::size_t pos);
  // Writes the state into io (mouse, buttons, wheel, modifiers, keys, typed
  // characters), with the time step dt [s]; the wheel and characters are consumed.
  void apply(ImGuiIO& io, float dt);
  bool any_button_down() const;

 private:
  float x_ = -1.0f, y_ = -1.0f;  // frame pixels; negative: outside
  bool buttons_[5] = {};
  float wheel_x_ = 0.0f, wheel_y_ = 0.0f;
  int mods_ = 0;
  std::vector<bool> keys_ = std::vector<bool>(32, false);
  std::vector<unsigned> text_;
};

}  // namespace slidelink::serve
