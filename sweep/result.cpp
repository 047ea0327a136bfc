#include "sweep/result.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/atomic_file.hpp"
#include "core/csv.hpp"

namespace slidelink::sweep {

std::array<unsigned char, 3> group_colour(std::size_t i, std::size_t n) {
  const double h = 6.0 * static_cast<double>(i) / static_cast<double>(std::max<std::size_t>(n, 1));
  const double v = i % 2 ? 0.62 : 0.88, sat = 0.80;  // neighbours in hue differ in lightness too
  const double c = v * sat, x = c * (1 - std::abs(std::fmod(h, 2.0) - 1)), m = v - c;
  double r = 0, g = 0, b = 0;
  switch (static_cast<int>(h) % 6) {
    case 0: r = c, g = x; break;
    case 1: r = x, g = c; break;
    case 2: g = c, b = x; break;
    case 3: g = x, b = c; break;
    case 4: r = x, b = c; break;
    default: r = c, b = x; break;
  }
  auto byte = [&](double u) { return static_cast<unsigned char>(std::lround(255.0 * (u + m))); };
  return {byte(r), byte(g), byte(b)};
}

using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

double profile_end(const Profile& p) {
  switch (p.kind) {
    case ProfileKind::hold: return 0.0;
    case ProfileKind::constant_rate: return p.rate == 0.0 ? 0.0 : INFINITY;
    case ProfileKind::cycloidal: return p.delta == 0.0 ? 0.0 : p.begin + p.time;
  }
  return INFINITY;
}

// NaN as JSON null, and back.
json num(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }
double num(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : NAN;
}

// %.10g through to_chars, as the CSV traces; NaN and inf as an empty field.
void cell(std::string& out, double x) {
  out += ',';
  if (!std::isfinite(x)) return;
  char b[32];
  out.append(b, static_cast<std::size_t>(std::to_chars(b, b + sizeof b, x, std::chars_format::general, 10).ptr - b));
}
void cell(std::string& out, const std::string& s) {  // quoted when it must be (RFC 4180)
  out += ',';
  if (s.find_first_of(",\"\n\r") == std::string::npos) {
    out += s;
    return;
  }
  out += '"';
  for (char c : s) {
    if (c == '"') out += '"';
    out += c == '\n' || c == '\r' ? ' ' : c;
  }
  out += '"';
}


}  // namespace

double motion_end(const Model& m) {
  double t = 0.0;
  const Profile* profiles[3] = {&m.theta1, &m.theta2, &m.slide};
  for (int i = 0; i < 3; ++i) {
    const JointDrive& d = m.drives[static_cast<std::size_t>(i)];
    double e;
    if (!d.free)
      e = profile_end(*profiles[i]);
    else if (d.force.kind == ForceLaw::Kind::pd)
      e = profile_end(d.force.reference);
    else
      e = INFINITY;
    t = std::max(t, e);
  }
  return t;
}

void Metrics::add(double t, double u, double moment, double torque1, double torque2, double slide_force) {
  const double u2 = u * u;
  if (!any_) {
    t0_ = t;
  } else {
    int_u2_ += 0.5 * (u2 + u2_prev_) * (t - t_prev_);
  }
  any_ = true;
  t_prev_ = t, u2_prev_ = u2;
  peak_tip = std::max(peak_tip, std::abs(u));
  peak_moment = std::max(peak_moment, std::abs(moment));
  // std::max(a, NaN) keeps a: NaN (not computed, e.g. the spectral reference) is kept apart.
  auto peak = [](double& p, double x) { p = std::isnan(x) || std::isnan(p) ? NAN : std::max(p, std::abs(x)); };
  peak(peak_torque1, torque1), peak(peak_torque2, torque2), peak(peak_slide_force, slide_force);
  if (t >= t_stop - 1e-12 * std::max(1.0, std::abs(t_stop))) {
    res_min_ = std::min(res_min_, u);
    res_max_ = std::max(res_max_, u);
  }
}

void Metrics::finish() {
  const double span = t_prev_ - t0_;
  rms_tip = span > 0 ? std::sqrt(int_u2_ / span) : std::sqrt(u2_prev_);
  // A window of one sample (the motion stops at the last one) says nothing of a vibration.
  residual = res_max_ >= res_min_ && t_stop < t_prev_ ? 0.5 * (res_max_ - res_min_) : NAN;
}

json to_json(const Result& r) {
  json j{{"format", 1},           {"id", r.id},          {"status", r.status},
         {"exit_code", r.exit_code}, {"cause", r.cause}, {"t_end", r.t_end},
         {"steps", r.steps},      {"rejected", r.rejected}, {"cpu_s", r.cpu_s},
         {"trace_bytes", r.trace_bytes}, {"host", r.host}};
  const Metrics& m = r.metrics;
  j["metrics"] = {{"motion_end", num(m.t_stop)},       {"peak_abs_tip", num(m.peak_tip)},
                  {"rms_tip", num(m.rms_tip)},         {"residual_amp", num(m.residual)},
                  {"peak_abs_exit_moment", num(m.peak_moment)}, {"peak_abs_torque1", num(m.peak_torque1)},
                  {"peak_abs_torque2", num(m.peak_torque2)},    {"peak_abs_slide_force", num(m.peak_slide_force)}};
  if (r.estimate) {
    const Estimate& e = *r.estimate;
    j["estimate"] = {{"time_max", num(e.time_max)},   {"time_rms", num(e.time_rms)},
                     {"space_max", num(e.space_max)}, {"space_rms", num(e.space_rms)},
                     {"space_order", num(e.space_order)}, {"failure", e.failure}};
  }
  return j;
}

std::optional<Result> result_from_json(const json& j) {
  if (!j.is_object() || j.value("format", 0) != 1 || !j.contains("id") || !j["id"].is_string() ||
      !j.contains("status") || !j["status"].is_string() || !j.contains("metrics") || !j["metrics"].is_object())
    return std::nullopt;
  Result r;
  try {
    r.id = j["id"];
    r.status = j["status"];
    r.exit_code = j.value("exit_code", 0);
    r.cause = j.value("cause", "");
    r.t_end = num(j, "t_end");
    r.steps = j.value("steps", 0L);
    r.rejected = j.value("rejected", 0L);
    r.cpu_s = num(j, "cpu_s");
    r.trace_bytes = j.value("trace_bytes", 0L);
    r.host = j.value("host", "");
    const json& m = j["metrics"];
    r.metrics.t_stop = m.contains("motion_end") && m["motion_end"].is_null() ? INFINITY : num(m, "motion_end");
    r.metrics.peak_tip = num(m, "peak_abs_tip");
    r.metrics.rms_tip = num(m, "rms_tip");
    r.metrics.residual = num(m, "residual_amp");
    r.metrics.peak_moment = num(m, "peak_abs_exit_moment");
    r.metrics.peak_torque1 = num(m, "peak_abs_torque1");
    r.metrics.peak_torque2 = num(m, "peak_abs_torque2");
    r.metrics.peak_slide_force = num(m, "peak_abs_slide_force");
    if (const auto e = j.find("estimate"); e != j.end() && e->is_object()) {
      Estimate est;
      est.time_max = num(*e, "time_max"), est.time_rms = num(*e, "time_rms");
      est.space_max = num(*e, "space_max"), est.space_rms = num(*e, "space_rms");
      est.space_order = num(*e, "space_order");
      est.failure = e->value("failure", "");
      r.estimate = est;
    }
  } catch (const json::exception&) {
    return std::nullopt;
  }
  return r;
}

std::string run_dir(const std::string& dir, const std::string& id) { return dir + "/runs/" + id; }
std::string plan_path(const std::string& dir) { return dir + "/sweep.json"; }
std::string index_path(const std::string& dir) { return dir + "/runs.txt"; }
std::string summary_path(const std::string& dir) { return dir + "/summary.csv"; }
std::string log_path(const std::string& dir) { return dir + "/sweep.log"; }

std::optional<Result> complete_result(const std::string& dir, const std::string& id, bool need_estimate) {
  const std::string rd = run_dir(dir, id);
  const std::string text = read_text(rd + "/result.json");
  if (text.empty()) return std::nullopt;
  const json j = json::parse(text, nullptr, false);
  std::optional<Result> r = result_from_json(j);
  if (!r || r->id != id) return std::nullopt;
  if (need_estimate && !r->estimate && r->status == "ok") return std::nullopt;
  if (r->status == "ok") {
    struct stat st {};
    if (::stat((rd + "/trace.csv").c_str(), &st) != 0 || st.st_size != r->trace_bytes) return std::nullopt;
  }
  return r;
}

void write_plan(const std::string& dir, const Plan& plan) {
  json runs = json::array();
  std::string index;
  index.reserve(plan.runs.size() * 17);
  for (const Run& r : plan.runs) {
    runs.push_back({{"index", r.index}, {"id", r.id}, {"values", r.values}});
    index += r.id;
    index += '\n';
  }
  json axes = json::array();
  for (const Axis& a : plan.axes) axes.push_back({{"key", a.key}, {"values", a.values}});
  const json j{{"format", 1},      {"name", plan.name}, {"description", plan.description},
               {"combine", plan.zip ? "zip" : "grid"}, {"error_estimate", plan.error_estimate},
               {"axes", axes},     {"runs", runs}};
  fs::create_directories(dir + "/runs");
  for (const Run& r : plan.runs) {
    const std::string c = run_dir(dir, r.id) + "/case.json";
    if (!fs::exists(c)) write_file_atomic(c, r.case_json.dump(2) + "\n");
  }
  write_file_atomic(plan_path(dir), j.dump(1) + "\n");
  write_file_atomic(index_path(dir), index);
}

Plan read_plan(const std::string& dir) {
  const std::string text = read_text(plan_path(dir));
  if (text.empty()) throw SpecError("", "no sweep plan in " + dir + " (" + plan_path(dir) + " is missing: run slidelink sweep SPEC --out " + dir + " or --emit)");
  const json j = json::parse(text, nullptr, false);
  if (!j.is_object() || j.value("format", 0) != 1) throw SpecError("", plan_path(dir) + " is not a sweep plan");
  Plan p;
  try {
    p.name = j.value("name", "");
    p.description = j.value("description", "");
    p.zip = j.value("combine", "grid") == "zip";
    p.error_estimate = j.value("error_estimate", false);
    for (const json& a : j.at("axes")) p.axes.push_back({a.at("key"), a.at("values").get<std::vector<json>>()});
    for (const json& r : j.at("runs")) {
      Run run;
      run.index = r.at("index");
      run.id = r.at("id");
      run.values = r.at("values").get<std::vector<json>>();
      p.runs.push_back(std::move(run));
    }
  } catch (const json::exception& e) {
    throw SpecError("", plan_path(dir) + ": " + e.what());
  }
  return p;
}

std::vector<std::string> read_index(const std::string& dir) {
  std::ifstream in(index_path(dir));
  if (!in) throw SpecError("", "no sweep in " + dir + " (" + index_path(dir) + " is missing)");
  std::vector<std::string> ids;
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) ids.push_back(line);
  return ids;
}

Summary build_summary(const std::string& dir, const Plan& plan) {
  Summary s;
  std::string& o = s.csv;
  o = "index,run";
  for (const Axis& a : plan.axes) cell(o, a.key);
  o += ",status,exit_code,cause,t_end_s,peak_abs_tip_m,rms_tip_m,motion_end_s,residual_amp_m,"
       "peak_abs_exit_moment_Nm,peak_abs_torque1_Nm,peak_abs_torque2_Nm,peak_abs_slide_force_N";
  if (plan.error_estimate) o += ",est_time_max_m,est_time_rms_m,est_space_max_m,est_space_rms_m,est_space_order";
  o += ",steps,rejected,cpu_s\n";
  for (const Run& run : plan.runs) {
    o += std::to_string(run.index);
    cell(o, run.id);
    for (const json& v : run.values) cell(o, value_text(v));
    const std::optional<Result> r = complete_result(dir, run.id, plan.error_estimate);
    std::string label;
    for (std::size_t k = 0; k < plan.axes.size() && k < run.values.size(); ++k)
      label += (k ? ", " : "") + plan.axes[k].key + "=" + value_text(run.values[k]);
    if (!r) {
      ++s.missing;
      s.problems.push_back("run " + std::to_string(run.index) + " (" + label + "): missing");
      o += ",missing,,";
      for (int i = 0; i < 9 + (plan.error_estimate ? 5 : 0) + 3; ++i) o += ',';
      o += '\n';
      continue;
    }
    const bool good = r->status == "ok";
    good ? ++s.ok : ++s.failed;
    if (!good) s.problems.push_back("run " + std::to_string(run.index) + " (" + label + "): " + r->status + ": " + r->cause);
    std::string cause = r->cause;
    if (r->estimate && !r->estimate->failure.empty()) cause += (cause.empty() ? "" : "; ") + ("estimate: " + r->estimate->failure);
    cell(o, r->status);
    o += ',' + std::to_string(r->exit_code);
    cell(o, cause);
    cell(o, r->t_end);
    const Metrics& m = r->metrics;
    const double no = NAN;
    cell(o, good ? m.peak_tip : no), cell(o, good ? m.rms_tip : no), cell(o, m.t_stop);
    cell(o, good ? m.residual : no), cell(o, good ? m.peak_moment : no);
    cell(o, good ? m.peak_torque1 : no), cell(o, good ? m.peak_torque2 : no), cell(o, good ? m.peak_slide_force : no);
    if (plan.error_estimate) {
      const Estimate e = r->estimate ? *r->estimate : Estimate{};
      cell(o, e.time_max), cell(o, e.time_rms), cell(o, e.space_max), cell(o, e.space_rms), cell(o, e.space_order);
    }
    o += ',' + std::to_string(r->steps) + ',' + std::to_string(r->rejected);
    cell(o, r->cpu_s);
    o += '\n';
  }
  return s;
}

void log_event(const std::string& dir, const std::string& line) {
  const int fd = ::open(log_path(dir).c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) return;  // the log is a record, not an output: a run goes on without it
  const std::string l = line + "\n";
  [[maybe_unused]] const ssize_t n = ::write(fd, l.data(), l.size());
  ::close(fd);
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace slidelink::sweep
