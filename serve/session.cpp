#include "serve/session.hpp"

#include <imgui.h>
#include <imgui_internal.h>  // ErrorCheckEndFrameRecover

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <filesystem>
#include <map>
#include <optional>
#include <mutex>
#include <thread>

#include "core/csv.hpp"
#include "core/load.hpp"
#include "render/canvas.hpp"
#include "render/frame_sink.hpp"
#include "render/scene.hpp"
#include "serve/panel.hpp"

namespace slidelink::serve {

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;
using render::Canvas;
using render::Image;
using render::RunRecord;
using render::SceneOptions;
using render::SceneRenderer;

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

std::int64_t epoch_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Thrown from the run's observer when a newer edit supersedes it.
struct Superseded {};

}  // namespace

double run_bytes(const Model& m, int record_fps) {
  // Per kept sample: its FrameState with q on the heap, the CSV row
  // (columns of up to ~16 characters), the charts' four floats.
  const double columns = static_cast<double>(std::count(CsvTrace::header(), CsvTrace::header() + std::strlen(CsvTrace::header()), ',') + 1);
  const double frame = sizeof(render::FrameState) + 8.0 * m.dofs + 32.0;
  const double rows = std::floor(m.duration / m.output_interval) + 1;
  const double recorded = std::floor(m.duration * record_fps) + 1;  // a recording simulates again at 1/fps
  return rows * (frame + 16.0 * columns + 16.0) + recorded * frame;
}

namespace {

// A run of `j`: the frames at the case's output interval (the CSV's rows,
// so the CSV is `slidelink run`'s, byte for byte) with the charts' series.
std::shared_ptr<RunOutcome> run_case(const json& j, const std::string& name, std::uint64_t gen, const SessionOptions& opt,
                                     std::atomic<double>& progress, const std::atomic<bool>& cancel) {
  auto out = std::make_shared<RunOutcome>();
  out->gen = gen;
  out->case_json = j;
  const auto t0 = Clock::now();
  try {
    const Model m = model_from_json(j, name);
    if (m.beam.discretisation == Discretisation::spectral) {
      out->error = "beam.discretisation: spectral runs are not drawn (the scene draws the FE mesh)";
      return out;
    }
    // Everything of a run stays in memory (playback, the CSV, a recording):
    // a typed duration must not take the machine's.
    const double rows = std::floor(m.duration / m.output_interval) + 1;
    const double bytes = run_bytes(m, opt.record_fps);
    if (bytes > opt.max_run_bytes) {
      char msg[320];
      std::snprintf(msg, sizeof msg,
                    "duration: %.0f samples (duration / output.interval) would hold about %.0f MB, more than serve keeps "
                    "for one run (%.0f MB, --max-run-mb): shorten duration or raise output.interval",
                    rows, bytes / 1e6, opt.max_run_bytes / 1e6);
      out->error = msg;
      return out;
    }
    CsvTrace trace(m);
    auto rec = std::make_shared<RunRecord>(render::record_run(m, m.output_interval, {}, [&](const Sample& s) {
      if (cancel.load(std::memory_order_relaxed)) throw Superseded{};
      trace.add(s);
      progress.store(s.t / m.duration, std::memory_order_relaxed);
    }));
    out->wall_ms = 1e3 * seconds(Clock::now() - t0);
    if (!rec->ok || rec->frames.empty()) {
      // The solver's message already says what failed ("numerical failure (...)"): not said twice.
      out->error = rec->failure.rfind("numerical failure", 0) == 0 ? rec->failure : "numerical failure: " + rec->failure;
      return out;
    }
    for (std::size_t k = 0; k < rec->frames.size(); ++k) {
      const render::FrameState& f = rec->frames[k];
      out->tip_mm.push_back(static_cast<float>(1e3 * rec->tip_deflection(k)));
      out->torque1.push_back(static_cast<float>(f.joints.torque1));
      out->torque2.push_back(static_cast<float>(f.joints.torque2));
      out->slide_force.push_back(static_cast<float>(f.joints.slide_force));
      out->tip_peak_mm = std::max(out->tip_peak_mm, std::abs(out->tip_mm.back()));
    }
    out->csv = trace.text();
    out->record = std::move(rec);
  } catch (const LoadError& e) {
    out->error = e.what();
  }
  return out;
}

// [A-Za-z0-9_-] of a case name, for the recordings' file names.
std::string file_stem(const std::string& name) {
  std::string s;
  for (char c : name) s += std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' ? c : '_';
  if (s.empty() || s.size() > 64) s = s.empty() ? "case" : s.substr(0, 64);
  return s;
}

// The CSS cursor for ImGui's wish.
const char* css_cursor(ImGuiMouseCursor c) {
  switch (c) {
    case ImGuiMouseCursor_TextInput: return "text";
    case ImGuiMouseCursor_ResizeEW: return "ew-resize";
    case ImGuiMouseCursor_ResizeNS: return "ns-resize";
    case ImGuiMouseCursor_Hand: return "pointer";
    case ImGuiMouseCursor_NotAllowed: return "not-allowed";
    default: return "default";
  }
}

}  // namespace

// A recording: the MP4 is drawn on the render thread (ImGui's context is
// process-wide) from frames a thread of its own simulates at 1/fps, as
// `slidelink render` would; the CSV and the case are written when it is done.
struct RecordJob {
  int id = 0;
  std::string stem;
  std::filesystem::path dir;
  std::shared_ptr<const RunOutcome> run;
  SceneOptions scene_opt;
  int width = 0, height = 0, fps = 30;
  std::atomic<bool> cancel{false};
  std::atomic<bool> frames_ready{false};
  std::atomic<double> sim_progress{0.0};
  std::thread sim;
  std::optional<RunRecord> frames;  // written by sim before frames_ready
  std::string error;                // likewise
  // Render-thread side.
  std::unique_ptr<Canvas> canvas;
  std::unique_ptr<SceneRenderer> scene;
  std::unique_ptr<render::FrameSink> mp4;
  std::size_t next = 0;
  Image img;

  ~RecordJob() {
    cancel = true;
    if (sim.joinable()) sim.join();
  }
  double progress() const {
    if (!frames_ready) return 0.5 * sim_progress.load();
    return 0.5 + 0.5 * static_cast<double>(next) / static_cast<double>(std::max<std::size_t>(1, frames->frames.size()));
  }
};

struct Recording {
  int id = 0;
  std::string stem;
  std::filesystem::path dir;
};

// One page's view (issue 33: a page of another size no longer resizes every
// page's frames): its size, its frames and its own ImGui context (a canvas),
// so that its widgets' state (a field being typed in, an open tree, the
// scroll) is its own; the case, the time shown and the runs are shared.
struct View {
  // Under Impl::mu.
  std::deque<InputBatch> inbox;
  int view_w = 1280, view_h = 720;
  int waiters = 0;
  bool latest_taken = false;  // the newest frame went to its page: someone watches
  std::shared_ptr<const Frame> latest;
  std::uint64_t acked_input = 0;
  json snapshot = json::object();  // its part of status(): size, layout, cursor
  Clock::time_point seen = Clock::now();
  // The render thread's.
  std::unique_ptr<Canvas> canvas;
  std::unique_ptr<SceneRenderer> scene;
  std::string scene_error;
  InputState input;
  Layout layout;
  Image img;
  std::shared_ptr<const Image> sent;  // the last published frame's pixels
  std::uint64_t seq = 0, input_taken = 0;
  Clock::time_point last_frame = Clock::now(), last_paint = Clock::now();
  const char* cursor = "default";
  double render_ms = 0.0;  // the last rasterised frame's
  std::int64_t recv_us = 0, wake_us = 0, drawn_us = 0;  // the last input's trace (Frame)
  bool dirty = true;  // the picture may differ from the last one sent
  int settle = 0;     // frames still to draw after input, until the picture stops changing
};

// Views kept at most, and how long one unseen (no frame asked for) is kept.
constexpr std::size_t kMaxViews = 8;
constexpr std::chrono::seconds kViewIdle{30};

struct Session::Impl {
  SessionOptions opt;
  std::string name;
  json original;  // the case as loaded, for describe_edit

  // Shared between the HTTP handlers, the render thread and the run thread.
  mutable std::mutex mu;
  std::condition_variable wake;      // the render thread
  std::condition_variable wake_run;  // the run thread
  std::condition_variable frame_cv;  // frame waiters
  bool stopping = false;
  std::map<std::string, std::unique_ptr<View>> views;  // added by the handlers, removed by the render thread
  bool rerun_request = false, record_request = false;
  Counters counters;
  json snapshot = json::object();  // the render thread's shared state for status() (each view adds its own)
  std::optional<json> run_job;
  std::uint64_t run_gen = 0;
  bool running = false;
  std::shared_ptr<const RunOutcome> finished;  // for the render thread
  std::vector<Recording> records;
  std::atomic<bool> cancel_run{false};
  bool user_cancel = false;          // the run under way was cancelled (not superseded by an edit)
  std::atomic<double> run_progress{0.0};
  Clock::time_point run_started = Clock::now();

  std::thread render_thread, run_thread;

  // The render thread's own.
  View* cur = nullptr;  // the view being drawn
  std::shared_ptr<const RunOutcome> shown;
  std::string run_error, record_error;
  PanelState ps;
  std::mutex whole_mu;                // whole_encoder, used by the HTTP handlers
  std::unique_ptr<FrameEncoder> whole_encoder;
  std::unique_ptr<FrameEncoder> encoder;
  std::unique_ptr<RecordJob> job;
  int next_record = 1;
  Clock::time_point last_tick = Clock::now();

  Impl(json j, std::string n, SessionOptions o) : opt(std::move(o)), name(std::move(n)) {
    ps.draft = j;
    original = j;
    encoder = std::make_unique<FrameEncoder>(opt.codec, opt.jpeg_quality);
    whole_encoder = std::make_unique<FrameEncoder>(opt.codec, opt.jpeg_quality);
    run_job = std::move(j);
    run_thread = std::thread([this] { run_loop(); });
    render_thread = std::thread([this] { render_loop(); });
  }

  void stop() {
    {
      std::lock_guard lk(mu);
      stopping = true;
    }
    cancel_run = true;
    wake.notify_all();
    wake_run.notify_all();
    frame_cv.notify_all();
    if (render_thread.joinable()) render_thread.join();
    if (run_thread.joinable()) run_thread.join();
  }

  // --- run thread -------------------------------------------------------
  void run_loop() {
    std::unique_lock lk(mu);
    for (;;) {
      wake_run.wait(lk, [&] { return stopping || run_job.has_value(); });
      if (stopping) return;
      const json j = std::move(*run_job);
      run_job.reset();
      const std::uint64_t gen = ++run_gen;
      running = true;
      cancel_run = false;
      user_cancel = false;
      run_progress = 0.0;
      run_started = Clock::now();
      lk.unlock();
      std::shared_ptr<RunOutcome> out;
      try {
        out = run_case(j, name, gen, opt, run_progress, cancel_run);
      } catch (const Superseded&) {
        std::lock_guard g(mu);
        if (user_cancel && !run_job) {  // cancelled: said so; the run shown stays
          out = std::make_shared<RunOutcome>();
          out->gen = gen;
          out->error = "rerun cancelled at " + std::to_string(static_cast<int>(100 * run_progress.load())) +
                       "% (the run shown is the last one that finished)";
        }
      } catch (const std::exception& e) {  // out of memory, a render error: reported, never fatal
        out = std::make_shared<RunOutcome>();
        out->gen = gen;
        out->error = e.what();
      }
      lk.lock();
      running = run_job.has_value();
      if (out) {
        finished = std::move(out);
        ++counters.runs;
      }
      wake.notify_all();
    }
  }

  void cancel() {  // under mu
    if (!running) return;
    run_job.reset();
    user_cancel = true;
    cancel_run = true;
    wake_run.notify_all();
  }

  void submit(json j) {  // under mu
    // The case as run says how it was edited (overlay, MP4, recorded case), not the original's caption.
    if (j != original) j["description"] = describe_edit(original, j);
    run_job = std::move(j);
    cancel_run = true;  // the run under way, if any, is superseded
    wake_run.notify_all();
  }

  // --- render thread ----------------------------------------------------
  std::size_t frame_index() const {
    if (!shown || !shown->record) return 0;
    const auto& r = *shown->record;
    const double k = std::round(ps.t / r.interval);
    return static_cast<std::size_t>(std::clamp(k, 0.0, static_cast<double>(r.frames.size() - 1)));
  }

  void rebuild_scene() {
    cur->scene.reset();
    cur->scene_error.clear();
    if (!shown || !shown->record || !cur->canvas) return;
    SceneOptions so;
    so.magnify = ps.auto_magnify ? 0.0 : ps.magnify;
    so.trace = ps.trace;
    so.reserve_right = panel_width(cur->canvas->width());
    try {
      cur->scene = std::make_unique<SceneRenderer>(*shown->record, cur->canvas->width(), cur->canvas->height(), so);
    } catch (const std::exception& e) {
      cur->scene_error = e.what();
    }
  }

  // A text field of the view's ImGui context is being edited (ImGui's own state, not the stale WantTextInput).
  bool typing() const {
    const ImGuiContext* g = ImGui::GetCurrentContext();
    return g && g->ActiveId != 0 && g->ActiveId == g->InputTextState.ID;
  }

  void ensure_canvas(int w, int h) {
    if (cur->canvas && cur->canvas->width() == w && cur->canvas->height() == h) return;
    // A new size is a new canvas and ImGui context: not while a field is being
    // typed in, which would close it (the page scales the frame meanwhile).
    if (cur->canvas && typing()) return;
    cur->canvas.reset();  // one GL context at a time for the view
    cur->canvas = std::make_unique<Canvas>(w, h, render::font_px_for(h));
    // Only the changed tiles rasterised (docs/serve.md); SLIDELINK_SERVE_FULL_RASTER=1 draws every frame whole.
    static const bool full = std::getenv("SLIDELINK_SERVE_FULL_RASTER") && std::string(std::getenv("SLIDELINK_SERVE_FULL_RASTER")) == "1";
    cur->canvas->set_partial(!full);
    View* v = cur;
    cur->canvas->set_input([v](ImGuiIO& io) {
      const auto now = Clock::now();
      const float dt = static_cast<float>(std::clamp(seconds(now - v->last_frame), 1e-4, 0.25));
      v->last_frame = now;
      io.ConfigInputTextCursorBlink = false;  // a caret blinks only if frames are drawn while idle
      v->input.apply(io, dt);
    });
    rebuild_scene();
  }

  // One ImGui frame of the view: the controls, then the scene at the time
  // they leave. Rasterised into img when `raster`, else only stepped.
  bool ui_frame(bool raster) {
    if (cur->scene)
      cur->scene->begin_frame(*cur->canvas);
    else
      cur->canvas->begin(render::palette::background);
    try {
      ui_body();
    } catch (...) {  // leave ImGui's frame closed whatever went wrong in it
      ImGui::ErrorCheckEndFrameRecover(nullptr);
      cur->canvas->discard();
      throw;
    }
    // Rasterised only when its draw data differs from the last one drawn.
    const bool drew = raster ? cur->canvas->end_if_changed(cur->img) : (cur->canvas->discard(), false);
    std::lock_guard lk(mu);
    ++counters.imgui_frames;
    if (drew) ++counters.renders;
    return drew;
  }

  void ui_body() {
    cur->layout.clear();
    PanelView v;
    v.shown = shown.get();
    {
      std::lock_guard lk(mu);
      v.running = running;
      for (const Recording& r : records) v.records.push_back(r.stem);
    }
    v.progress = run_progress.load();
    v.run_elapsed_s = seconds(Clock::now() - run_started);
    v.error = !run_error.empty() ? run_error : cur->scene_error;
    v.recording = job != nullptr;
    v.record_progress = job ? job->progress() : 0.0;
    v.record_error = record_error;
    v.out_dir = opt.out_dir;
    v.scene_magnify = cur->scene ? cur->scene->magnify() : 1.0;
    v.width = cur->canvas->width(), v.height = cur->canvas->height();
    const PanelActions a = draw_panel(ps, v, cur->layout);
    if (a.rescene) rebuild_scene();
    if (a.rerun) {
      std::lock_guard lk(mu);
      submit(ps.draft);
    }
    if (a.record) start_record();
    if (a.cancel) {
      std::lock_guard lk(mu);
      cancel();
    }
    if (cur->scene) cur->scene->compose(*cur->canvas, frame_index());
    cur->cursor = css_cursor(ImGui::GetMouseCursor());
  }

  void start_record() {
    if (job || !shown || !shown->record || !cur->canvas) return;
    auto j = std::make_unique<RecordJob>();
    j->dir = opt.out_dir;
    const std::string base = file_stem(shown->record->model.name);
    std::error_code ec;
    for (;; ++next_record) {  // a name no file has yet
      char num[16];
      std::snprintf(num, sizeof num, "-%03d", next_record);
      j->stem = base + num;
      bool used = false;
      for (const char* ext : {".csv", ".mp4", ".json"}) used = used || std::filesystem::exists(j->dir / (j->stem + ext), ec);
      if (!used) break;
    }
    ++next_record;
    j->run = shown;
    j->scene_opt.magnify = cur->scene ? cur->scene->magnify() : 0.0;
    j->scene_opt.trace = ps.trace;
    j->width = cur->canvas->width() & ~1, j->height = cur->canvas->height() & ~1;  // yuv420p: even
    j->fps = opt.record_fps;
    record_error.clear();
    RecordJob* p = j.get();
    j->sim = std::thread([this, p] {
      try {
        const Model& m = p->run->record->model;
        p->frames.emplace(render::record_run(m, 1.0 / p->fps, {}, [p, &m](const Sample& s) {
          if (p->cancel.load(std::memory_order_relaxed)) throw Superseded{};
          p->sim_progress = s.t / m.duration;
        }));
        if (!p->frames->ok)
          p->error = p->frames->failure.rfind("numerical failure", 0) == 0 ? p->frames->failure
                                                                           : "numerical failure: " + p->frames->failure;
      } catch (const Superseded&) {
        p->error = "cancelled";
      } catch (const std::exception& e) {
        p->error = e.what();
      }
      p->frames_ready = true;
      std::lock_guard lk(mu);
      wake.notify_all();
    });
    job = std::move(j);
  }

  // Some of the recording's work, for at most `budget_ms`.
  void record_slice(double budget_ms) {
    if (!job || !job->frames_ready) return;
    const auto t0 = Clock::now();
    try {
      if (!job->error.empty()) throw std::runtime_error(job->error);
      const RunRecord& fr = *job->frames;
      if (!job->mp4) {
        job->canvas = std::make_unique<Canvas>(job->width, job->height, render::font_px_for(job->height));
        job->scene = std::make_unique<SceneRenderer>(fr, job->width, job->height, job->scene_opt);
        job->mp4 = render::make_mp4_sink((job->dir / (job->stem + ".mp4")).string());
        job->mp4->open(job->width, job->height, job->fps);
      }
      while (job->next < fr.frames.size() && 1e3 * seconds(Clock::now() - t0) < budget_ms) {
        job->scene->draw(*job->canvas, job->next, job->img);
        job->mp4->write(job->img);
        ++job->next;
      }
      if (job->next < fr.frames.size()) return;
      job->mp4->finish();
      write_file_atomic((job->dir / (job->stem + ".csv")).string(), job->run->csv);
      write_file_atomic((job->dir / (job->stem + ".json")).string(), job->run->case_json.dump(2) + "\n");
      std::lock_guard lk(mu);
      records.push_back(Recording{static_cast<int>(records.size()) + 1, job->stem, job->dir});
    } catch (const std::exception& e) {
      record_error = std::string("recording failed: ") + e.what();
    }
    job.reset();  // an unfinished MP4's temporary goes with its sink
  }

  // `tiles`: where img differs from sent, when `based` (same size, a frame before it).
  void publish(bool changed, bool based, const std::vector<TileRect>& tiles) {
    std::shared_ptr<Frame> f;
    if (changed) {
      f = std::make_shared<Frame>();
      const auto t0 = Clock::now();
      auto pixels = std::make_shared<const Image>(cur->img);
      if (opt.deltas && based) {
        encode_tiles(cur->img, tiles, f->delta);
        f->base = cur->seq;  // the render thread's own counter: the frame sent before this one
      } else {  // no page takes tiles from this one: whole at once, as before
        std::call_once(f->whole_once, [&] { encoder->encode(cur->img, f->whole); });
      }
      f->encode_ms = 1e3 * seconds(Clock::now() - t0);
      f->recv_us = cur->recv_us, f->wake_us = cur->wake_us, f->drawn_us = cur->drawn_us, f->encoded_us = epoch_us();
      f->render_ms = cur->render_ms;
      f->mime = encoder->mime();
      f->width = cur->img.width, f->height = cur->img.height;
      f->t = shown && shown->record ? shown->record->frames[frame_index()].t : 0.0;
      f->run = shown ? shown->gen : 0;
      f->input = cur->input_taken;
      f->cursor = cur->cursor;
      f->pixels = pixels;
      cur->sent = std::move(pixels);
    }
    json snap = status_json(), vsnap = view_json();
    std::lock_guard lk(mu);
    if (f) {
      f->seq = ++cur->seq;
      f->records = static_cast<int>(records.size());
      cur->latest = f;
      cur->latest_taken = false;
      ++counters.encodes;
    }
    cur->acked_input = cur->input_taken;
    snapshot = std::move(snap);
    cur->snapshot = std::move(vsnap);
    frame_cv.notify_all();
  }

  // The view's part of status() (cur's).
  json view_json() const {
    json s;
    s["view"] = {cur->canvas ? cur->canvas->width() : 0, cur->canvas ? cur->canvas->height() : 0};
    s["cursor"] = cur->cursor;
    s["magnify"] = cur->scene ? cur->scene->magnify() : 0.0;
    json lay = json::object();
    for (const auto& [k, r] : cur->layout) lay[k] = {r[0], r[1], r[2], r[3]};
    s["layout"] = lay;
    s["scene_error"] = cur->scene_error;
    return s;
  }

  // The shared part of status() (the view's is view_json).
  json status_json() const {
    json s;
    s["t"] = shown && shown->record ? shown->record->frames[frame_index()].t : 0.0;
    s["playing"] = ps.playing;
    s["speed"] = ps.speed;
    s["draft"] = ps.draft;
    s["error"] = run_error;
    s["record_error"] = record_error;
    s["input_error"] = ps.input_error;
    s["recording"] = job != nullptr;
    if (shown && shown->record) {
      const auto& m = shown->record->model;
      s["shown"] = {{"run", shown->gen},
                    {"duration", m.duration},
                    {"samples", shown->record->frames.size()},
                    {"end_mass", m.beam.end_mass},
                    {"elements", m.beam.elements},
                    {"formulation", to_string(m.formulation)},
                    {"tip_peak_mm", shown->tip_peak_mm},
                    {"tip_end_mm", shown->tip_mm.back()},
                    {"wall_ms", shown->wall_ms},
                    {"magnify", 0.0}};
    }
    return s;
  }


  // Views no page asked a frame of for kViewIdle, and beyond kMaxViews the
  // least recently seen, go (with their canvases: on this thread). Under mu.
  void evict_views() {
    const auto now = Clock::now();
    for (auto it = views.begin(); it != views.end();) {
      const bool idle = it->second->waiters == 0 && now - it->second->seen > kViewIdle;
      it = idle ? views.erase(it) : std::next(it);
    }
    while (views.size() > kMaxViews) {
      auto oldest = views.end();
      for (auto it = views.begin(); it != views.end(); ++it)
        if (it->second->waiters == 0 && (oldest == views.end() || it->second->seen < oldest->second->seen)) oldest = it;
      if (oldest == views.end()) break;
      views.erase(oldest);
    }
  }

  // Waits for work, takes it, draws at most one published frame per view and pass.
  void render_loop() {
    std::unique_lock lk(mu);
    const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / opt.max_fps));
    struct Work {
      View* v;
      std::deque<InputBatch> batches;
      int w, h;
      bool watched, had_input = false;
    };
    for (;;) {
      const bool animating = ps.playing && shown && shown->record;
      const bool periodic = animating || running || job != nullptr;  // moving pictures, progress bars
      auto due = [&](const View& v) { return v.last_paint + (animating ? period : std::chrono::milliseconds(100)); };
      auto demand = [&](const View& v) { return v.waiters > 0 || v.latest_taken; };  // someone waits for, or just took, a frame
      auto ready = [&] {
        if (stopping || finished || rerun_request || record_request || (job && job->frames_ready)) return true;
        for (const auto& [id, v] : views)
          if (!v->inbox.empty() || (demand(*v) && (v->dirty || v->settle > 0 || (periodic && Clock::now() >= due(*v)))))
            return true;
        return false;
      };
      std::optional<Clock::time_point> next;  // the earliest periodic frame a watched view is due
      if (periodic)
        for (const auto& [id, v] : views)
          if (demand(*v)) next = next ? std::min(*next, due(*v)) : due(*v);
      if (next)
        wake.wait_until(lk, *next, ready);
      else
        wake.wait(lk, ready);
      if (stopping) break;
      evict_views();
      std::vector<Work> work;
      View* recent = nullptr;  // the view a POST /record records (the last one seen)
      for (auto& [id, v] : views) {
        if (demand(*v) && periodic && Clock::now() >= due(*v)) v->dirty = true;
        Work k{v.get(), {}, v->view_w, v->view_h, demand(*v)};
        k.batches.swap(v->inbox);
        work.push_back(std::move(k));
        if (!recent || v->seen > recent->seen) recent = v.get();
      }
      std::shared_ptr<const RunOutcome> done = std::move(finished);
      finished = nullptr;
      const bool want_rerun = std::exchange(rerun_request, false), want_record = std::exchange(record_request, false);
      lk.unlock();

      try {
        if (done && done->record) {
          shown = std::move(done);
          run_error.clear();
          ps.t = std::min(ps.t, shown->record->model.duration);
          for (Work& k : work) cur = k.v, rebuild_scene();
        } else if (done) {
          run_error = done->error;
        }
        const bool got_run = done != nullptr;
        if (want_rerun) {
          std::lock_guard g(mu);
          submit(ps.draft);
        }
        // Input: each step of it an ImGui frame of its view; all but the last only step ImGui.
        bool any_input = false;
        for (Work& k : work) {
          cur = k.v;
          ensure_canvas(k.w, k.h);
          if (!k.batches.empty()) cur->recv_us = k.batches.back().recv_us, cur->wake_us = epoch_us();
          for (std::size_t b = 0; b < k.batches.size(); ++b) {
            const auto& ev = k.batches[b].events;
            for (std::size_t pos = 0; pos < ev.size();) {
              pos = cur->input.take_frame(ev, pos);
              if (pos < ev.size() || b + 1 < k.batches.size()) ui_frame(false);
            }
            cur->input_taken = k.batches[b].seq;
            k.had_input = true;
          }
          // The last step gets its ImGui frame now even when no page waits for a
          // picture: the next batch's first step would overwrite it (an Enter
          // pressed in one batch and released in the next was lost).
          if (k.had_input && !k.watched) ui_frame(false);
          if (k.had_input) cur->settle = 2;
          any_input = any_input || k.had_input;
        }
        if (want_record && recent) cur = recent, start_record();
        const auto now = Clock::now();
        if (animating && !ps.scrubbing) {  // playback: simulated time follows the wall clock
          const double T = shown->record->model.duration;
          ps.t += ps.speed * std::min(seconds(now - last_tick), 0.25);
          if (ps.t >= T) {
            ps.t = ps.loop ? std::fmod(ps.t, T) : T;
            if (!ps.loop) ps.playing = false;
          }
        }
        last_tick = now;
        // What one page did (an edit, the time) every page shows.
        if (any_input || got_run || want_record) for (Work& k : work) k.v->dirty = true;
        for (Work& k : work) {
          cur = k.v;
          if (k.watched && (cur->dirty || cur->settle > 0) && cur->canvas) {
            const auto t_render = Clock::now();
            const bool drew = ui_frame(true);
            cur->last_paint = Clock::now();
            cur->render_ms = 1e3 * seconds(cur->last_paint - t_render);
            cur->drawn_us = epoch_us();
            const bool based = drew && cur->sent && cur->sent->width == cur->img.width && cur->sent->height == cur->img.height;
            std::vector<TileRect> tiles;
            if (based) tiles = changed_tiles(*cur->sent, cur->img);
            const bool changed = drew && (!based || !tiles.empty());
            cur->settle = changed && cur->settle > 0 ? cur->settle - 1 : 0;
            publish(changed, based, tiles);
            cur->dirty = false;
          } else if (k.had_input) {  // no picture, but GET /status and the frame request see it
            json vsnap = view_json();
            std::lock_guard g(mu);
            cur->acked_input = cur->input_taken;
            cur->snapshot = std::move(vsnap);
            frame_cv.notify_all();
          }
          // A resize held back while a field was typed in (ensure_canvas): due now it is not.
          if (cur->canvas && (cur->canvas->width() != k.w || cur->canvas->height() != k.h) && !typing()) cur->dirty = true;
        }
        {
          json snap = status_json();
          std::lock_guard g(mu);
          snapshot = std::move(snap);
          frame_cv.notify_all();
        }
        if (job) {
          bool busy = false;
          for (const Work& k : work) busy = busy || (k.watched && (animating || k.had_input || k.v->settle > 0));
          record_slice(busy ? 6.0 : 40.0);
          if (!job) for (Work& k : work) k.v->dirty = true;  // finished: its names appear
        }
      } catch (const std::exception& e) {  // GL or encoder trouble: shown, never fatal
        if (cur) cur->scene_error = std::string("render: ") + e.what(), cur->dirty = false;
        json snap = status_json();
        std::lock_guard g(mu);
        snapshot = std::move(snap);
      }
      cur = nullptr;
      lk.lock();
    }
    // Their canvases go on this thread; the views stay for the frame requests
    // still waking up (freed with the session, once the server has stopped).
    for (auto& [id, v] : views) v->scene.reset(), v->canvas.reset();
    lk.unlock();
    job.reset();
  }
};

Session::Session(json case_json, std::string name, SessionOptions opt)
    : impl_(std::make_unique<Impl>(std::move(case_json), std::move(name), std::move(opt))) {}

Session::~Session() { impl_->stop(); }

void Session::stop() { impl_->stop(); }

// The view of a page by its id ("" for clients that send none), made on first sight. Under mu.
View& view_of(std::map<std::string, std::unique_ptr<View>>& views, const std::string& id) {
  std::unique_ptr<View>& v = views[id];
  if (!v) v = std::make_unique<View>();
  v->seen = Clock::now();
  return *v;
}

void Session::push(InputBatch b) {
  std::lock_guard lk(impl_->mu);
  b.recv_us = epoch_us();
  View& v = view_of(impl_->views, b.view);
  if (b.width > 0) v.view_w = b.width, v.view_h = b.height;
  v.inbox.push_back(std::move(b));
  impl_->wake.notify_all();
}

FrameWait Session::wait_frame(const std::string& view, std::uint64_t after_frame, std::uint64_t after_input,
                              std::chrono::milliseconds timeout) {
  Impl& I = *impl_;
  std::unique_lock lk(I.mu);
  View& v = view_of(I.views, view);  // stays while it has a waiter (evict_views)
  ++v.waiters;
  I.wake.notify_all();
  I.frame_cv.wait_for(lk, timeout, [&] {
    return I.stopping || (v.latest && v.latest->seq > after_frame) || v.acked_input > after_input;
  });
  --v.waiters;
  v.seen = Clock::now();
  FrameWait r;
  if (v.latest && v.latest->seq > after_frame) {
    r.frame = v.latest;
    v.latest_taken = true;
    I.wake.notify_all();
  }
  r.input = v.acked_input;
  return r;
}

FrameBody Session::body(const Frame& f, std::uint64_t have, bool tiles) {
  if (tiles && f.base != 0 && f.base == have) return FrameBody{&f.delta, kTilesMime, true};
  std::call_once(f.whole_once, [&] {
    std::lock_guard lk(impl_->whole_mu);
    impl_->whole_encoder->encode(*f.pixels, f.whole);
  });
  return FrameBody{&f.whole, f.mime, false};
}

json Session::status(const std::string& view) const {
  const Impl& I = *impl_;
  std::lock_guard lk(I.mu);
  json s = I.snapshot;
  const auto it = I.views.find(view);
  const View* v = it != I.views.end() ? it->second.get() : nullptr;
  s["view"] = {0, 0};
  s["layout"] = json::object();
  s["cursor"] = "default";
  if (v && v->snapshot.contains("view")) {
    for (const char* k : {"view", "layout", "cursor"}) s[k] = v->snapshot[k];
    if (s.contains("shown")) s["shown"]["magnify"] = v->snapshot["magnify"];
    if (s["error"] == "" && v->snapshot["scene_error"] != "") s["error"] = v->snapshot["scene_error"];
  }
  s["views"] = I.views.size();
  s["case"] = I.name;
  s["running"] = I.running;
  s["progress"] = I.running ? I.run_progress.load() : 1.0;
  s["runs"] = I.counters.runs;
  s["frame"] = v && v->latest ? v->latest->seq : 0;
  s["counters"] = {{"renders", I.counters.renders},
                   {"imgui_frames", I.counters.imgui_frames},
                   {"encodes", I.counters.encodes},
                   {"runs", I.counters.runs}};
  json recs = json::array();
  for (const Recording& r : I.records)
    recs.push_back({{"id", r.id},
                    {"name", r.stem},
                    {"dir", I.opt.out_dir},
                    {"files", {{"csv", r.stem + ".csv"}, {"mp4", r.stem + ".mp4"}, {"json", r.stem + ".json"}}}});
  s["records"] = recs;
  return s;
}

void Session::rerun() {
  Impl& I = *impl_;
  std::lock_guard lk(I.mu);
  I.rerun_request = true;
  I.wake.notify_all();
}

void Session::cancel() {
  Impl& I = *impl_;
  std::lock_guard lk(I.mu);
  I.cancel();
  I.wake.notify_all();
}

void Session::record() {
  Impl& I = *impl_;
  std::lock_guard lk(I.mu);
  I.record_request = true;
  I.wake.notify_all();
}

std::optional<Download> Session::download(int id, const std::string& kind) const {
  const Impl& I = *impl_;
  std::lock_guard lk(I.mu);
  if (id < 1 || id > static_cast<int>(I.records.size())) return std::nullopt;
  const Recording& r = I.records[static_cast<std::size_t>(id - 1)];
  const char* mime = kind == "csv" ? "text/csv" : kind == "mp4" ? "video/mp4" : kind == "json" ? "application/json" : nullptr;
  if (!mime) return std::nullopt;
  return Download{(r.dir / (r.stem + "." + kind)).string(), r.stem + "." + kind, mime};
}

Counters Session::counters() const {
  std::lock_guard lk(impl_->mu);
  return impl_->counters;
}

}  // namespace slidelink::serve
