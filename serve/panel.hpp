#pragma once
// The controls window of slidelink serve: Dear ImGui widgets over the case's
// physics (formulation, transition element, n, end mass, the joints'
// motions, the solver), playback, the view and recording. Drawn on the
// render thread between SceneRenderer::begin_frame and compose.

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "render/run_record.hpp"

namespace slidelink::serve {

// A finished rerun: what the scene draws, the CSV rows of the same run
// (`slidelink run`'s bytes) and the case that reproduces it.
struct RunOutcome {
  std::uint64_t gen = 0;
  std::shared_ptr<const render::RunRecord> record;  // null: failed, `error` says why
  std::string csv;
  nlohmann::json case_json;
  std::string error;
  double wall_ms = 0.0;
  std::vector<float> tip_mm, torque1, torque2, slide_force;  // per frame, for the charts
  float tip_peak_mm = 0.0f;                                  // largest |tip deflection| [mm]
};

struct PanelState {         // what the controls edit
  nlohmann::json draft;     // the case as edited; it may not load
  bool playing = false, loop = true, scrubbing = false;
  float speed = 1.0f;       // simulated seconds per second
  double t = 0.0;           // time shown [s]
  bool auto_magnify = true, trace = true;
  float magnify = 10.0f;
  std::set<std::string> pending;  // edited widgets not yet committed (a typed value before Enter)
  std::map<std::string, nlohmann::json> before;  // their values when the edit began
  std::set<std::string> invalid;  // of those, the ones whose typed text is not a finite number
  std::string input_error;        // why the last commit was refused (shown until the next one)
};

struct PanelView {          // what the controls show
  const RunOutcome* shown = nullptr;
  bool running = false;
  double progress = 0.0;    // of the rerun [0, 1]
  double run_elapsed_s = 0.0;  // since the rerun started [s]
  std::string error;        // the last rerun's loader message or numerical failure
  bool recording = false;
  double record_progress = 0.0;
  std::string record_error;
  std::vector<std::string> records;  // names of the finished recordings
  std::string out_dir;
  double scene_magnify = 1.0;
  int width = 0, height = 0;  // frame [px]
};

struct PanelActions {
  bool rerun = false;    // the draft changed: run it
  bool record = false;   // record the run shown
  bool rescene = false;  // magnification or trace changed: rebuild the scene
  bool cancel = false;   // stop the rerun under way
};

// Widget rectangles {x0, y0, x1, y1} in frame pixels by name (GET /status), for automation.
using Layout = std::map<std::string, std::array<float, 4>>;

// The description of a case edited in the panel: what changed from
// `original` ("joints.slide.rate 0.3 -> 0.4"), then the original's; the
// original's own when nothing did. The overlay, the MP4 and the recorded case
// say it, not the paper's caption of a case no longer shown.
std::string describe_edit(const nlohmann::json& original, const nlohmann::json& edited);

// The timeline's label at time t: the time of the frame shown (the nearest
// sample), as the overlay says it, not the slider's own value (3.012 against 3.010).
std::string time_label(const render::RunRecord& r, double t);

// Width of the controls window for a frame width. [px]
float panel_width(int frame_width);

PanelActions draw_panel(PanelState& s, const PanelView& v, Layout& layout);

}  // namespace slidelink::serve
