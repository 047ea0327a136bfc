#include "core/load.hpp"

#include "core/integrator.hpp"

#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <algorithm>
#include <set>
#include <type_traits>
#include <sstream>

namespace slidelink {

using nlohmann::json;

namespace {

std::string join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string type_name(const json& v) {
  if (v.is_number_integer() || v.is_number_unsigned()) return "an integer";
  if (v.is_number()) return "a number";
  if (v.is_string()) return "a string";
  if (v.is_boolean()) return "a boolean";
  if (v.is_object()) return "an object";
  if (v.is_array()) return "an array";
  return "null";
}

// One JSON object being read: every key read is remembered, so the keys
// nobody asked for are reported as unknown by finish().
class Reader {
 public:
  Reader(const json& j, std::string path) : j_(j), path_(std::move(path)) {
    if (!j_.is_object()) throw LoadError(path_, "expected an object, got " + type_name(j_));
  }
  bool has(const std::string& key) const { return j_.contains(key); }
  std::string path(const std::string& key) const { return join(path_, key); }

  const json* get(const std::string& key, bool required) {
    seen_.insert(key);
    auto it = j_.find(key);
    if (it == j_.end()) {
      if (!required) return nullptr;
      // A misspelt required key is reported as itself, not as the key it was meant to be.
      if (const std::string* typo = near_miss(key))
        throw LoadError(path(*typo), "unknown key (did you mean \"" + key + "\"?)");
      throw LoadError(path(key), "required key is missing");
    }
    return &*it;
  }

  double number(const std::string& key, std::optional<double> def = std::nullopt) {
    const json* v = get(key, !def);
    if (!v) return *def;
    if (!v->is_number()) throw LoadError(path(key), "expected a number, got " + type_name(*v));
    const double x = v->get<double>();
    if (!std::isfinite(x)) throw LoadError(path(key), "must be finite");
    return x;
  }
  double positive(const std::string& key, std::optional<double> def = std::nullopt) {
    const double x = number(key, def);
    if (!(x > 0.0)) throw LoadError(path(key), "must be > 0, got " + fmt(x));
    return x;
  }
  double nonnegative(const std::string& key, std::optional<double> def = std::nullopt) {
    const double x = number(key, def);
    if (x < 0.0) throw LoadError(path(key), "must be >= 0, got " + fmt(x));
    return x;
  }
  long integer(const std::string& key, std::optional<long> def = std::nullopt) {
    const json* v = get(key, !def);
    if (!v) return *def;
    if (v->is_number_float()) {
      const double x = v->get<double>();
      if (x != std::floor(x)) throw LoadError(path(key), "expected an integer, got " + fmt(x));
      if (std::abs(x) > 1e15) throw LoadError(path(key), "integer out of range, got " + fmt(x));  // before the cast (UB)
      return static_cast<long>(x);
    }
    if (!v->is_number_integer()) throw LoadError(path(key), "expected an integer, got " + type_name(*v));
    if (v->is_number_unsigned() && v->get<unsigned long>() > 1'000'000'000'000'000ul)
      throw LoadError(path(key), "integer out of range");
    return v->get<long>();
  }
  bool boolean(const std::string& key, std::optional<bool> def = std::nullopt) {
    const json* v = get(key, !def);
    if (!v) return *def;
    if (!v->is_boolean()) throw LoadError(path(key), "expected true or false, got " + type_name(*v));
    return v->get<bool>();
  }
  std::string string(const std::string& key, std::optional<std::string> def = std::nullopt) {
    const json* v = get(key, !def);
    if (!v) return *def;
    if (!v->is_string()) throw LoadError(path(key), "expected a string, got " + type_name(*v));
    return v->get<std::string>();
  }
  template <class E, std::size_t N>
  E choice(const std::string& key, const EnumName<E> (&options)[N],
           std::type_identity_t<std::optional<E>> def = std::nullopt) {
    const json* v = get(key, !def);
    if (!v) return *def;
    if (!v->is_string()) throw LoadError(path(key), "expected a string, got " + type_name(*v));
    const std::string s = v->get<std::string>();
    std::string names;
    for (const auto& [name, value] : options) {
      if (s == name) return value;
      names += names.empty() ? "" : ", ";
      names += std::string("\"") + name + "\"";
    }
    throw LoadError(path(key), "unknown value \"" + s + "\" (expected one of " + names + ")");
  }
  // An integer in [lo, hi].
  int integer_in(const std::string& key, long lo, long hi, std::optional<long> def = std::nullopt) {
    const long x = integer(key, def);
    if (x < lo || x > hi)
      throw LoadError(path(key), "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
                                     std::to_string(x));
    return static_cast<int>(x);
  }
  Reader object(const std::string& key, bool required = true) {
    static const json empty = json::object();
    const json* v = get(key, required);
    return Reader(v ? *v : empty, path(key));
  }
  void finish() const {
    for (auto it = j_.begin(); it != j_.end(); ++it)
      if (!seen_.count(it.key())) throw LoadError(path(it.key()), "unknown key");
  }

  static std::string fmt(double x) {
    std::ostringstream o;
    o << x;
    return o.str();
  }

 private:
  // The key not read so far that is closest to `key`, if it is a likely
  // misspelling of it (one edit for short keys, two from five letters).
  const std::string* near_miss(const std::string& key) const {
    const std::size_t limit = key.size() >= 5 ? 2 : 1;
    const std::string* best = nullptr;
    std::size_t best_d = limit + 1;
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      if (seen_.count(it.key())) continue;
      const std::size_t d = edit_distance(it.key(), key);
      if (d < best_d) best_d = d, best = &it.key();
    }
    return best;
  }
  // Optimal string alignment distance: insertions, deletions, substitutions
  // and adjacent transpositions ("lenght") each count one.
  static std::size_t edit_distance(const std::string& a, const std::string& b) {
    if (a.size() > 64 || b.size() > 64) return 65;
    std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
    for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
    for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i)
      for (std::size_t j = 1; j <= b.size(); ++j) {
        d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] != b[j - 1])});
        if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    return d[a.size()][b.size()];
  }

  const json& j_;
  std::string path_;
  std::set<std::string> seen_;
};

Profile read_profile(Reader r);

// A free joint: {"profile": "torque" | "force", "start", "rate" (default 0),
// and one of "constant": F, "table": [[t, F], ...] or "pd": {"kp", "kd", "reference": PROFILE}}.
Profile read_free(Reader r, const std::string& kind, JointDrive& d) {
  d.free = true;
  Profile p;
  p.kind = ProfileKind::constant_rate;  // the initial condition only
  p.start = r.number("start");
  p.rate = r.number("rate", 0.0);
  ForceLaw& f = d.force;
  const int given = r.has("constant") + r.has("table") + r.has("pd");
  if (given != 1)
    throw LoadError(r.path(given == 0 ? "constant" : "pd"),
                    "a \"" + kind + "\" joint takes exactly one of \"constant\", \"table\" or \"pd\"");
  if (r.has("constant")) {
    f.kind = ForceLaw::Kind::constant;
    f.value = r.number("constant");
  } else if (r.has("table")) {
    f.kind = ForceLaw::Kind::table;
    const json& t = *r.get("table", true);
    const std::string path = r.path("table");
    if (!t.is_array() || t.empty()) throw LoadError(path, "expected a non-empty array of [t, F] rows");
    constexpr std::size_t kMaxRows = 1'000'000;
    if (t.size() > kMaxRows) throw LoadError(path, "more than 1e6 rows");
    for (std::size_t i = 0; i < t.size(); ++i) {
      const std::string at = path + "[" + std::to_string(i) + "]";
      const json& row = t[i];
      if (!row.is_array() || row.size() != 2 || !row[0].is_number() || !row[1].is_number())
        throw LoadError(at, "expected a row [t, F] of two numbers");
      const double ti = row[0].get<double>(), Fi = row[1].get<double>();
      if (!std::isfinite(ti) || !std::isfinite(Fi)) throw LoadError(at, "must be finite");
      if (i > 0 && !(ti > f.table.back().t)) throw LoadError(at, "times must increase from row to row");
      f.table.push_back({ti, Fi});
    }
  } else {
    f.kind = ForceLaw::Kind::pd;
    Reader pd = r.object("pd");
    f.kp = pd.nonnegative("kp");
    f.kd = pd.nonnegative("kd", 0.0);
    f.reference = read_profile(pd.object("reference"));
    pd.finish();
  }
  r.finish();
  return p;
}

// A joint's definition: a prescribed profile, or free under a force (read_free).
Profile read_joint(Reader r, const char* force_kind, JointDrive& d) {
  if (const json* k = r.has("profile") ? r.get("profile", true) : nullptr;
      k && k->is_string() && (*k == "force" || *k == "torque")) {
    if (*k != force_kind)
      throw LoadError(r.path("profile"), std::string("this joint is driven by a \"") + force_kind +
                                             "\", not a \"" + k->get<std::string>() + "\"");
    return read_free(r, force_kind, d);
  }
  return read_profile(r);
}

Profile read_profile(Reader r) {
  Profile p;
  static constexpr EnumName<ProfileKind> kinds[] = {{"hold", ProfileKind::hold},
                                                    {"constant_rate", ProfileKind::constant_rate},
                                                    {"cycloidal", ProfileKind::cycloidal}};
  p.kind = r.choice("profile", kinds);
  p.start = r.number("start");
  switch (p.kind) {
    case ProfileKind::hold: break;
    case ProfileKind::constant_rate: p.rate = r.number("rate"); break;
    case ProfileKind::cycloidal:
      p.delta = r.number("delta");
      p.time = r.positive("time");
      p.begin = r.number("begin", 0.0);
      break;
  }
  r.finish();
  return p;
}

// The free length must stay in (0, L_t): profiles are monotone, so the ends
// of each monotone piece bound it.
void check_slide(const CaseDef& m, const std::string& path) {
  std::vector<double> ts = {0.0, m.duration};
  if (m.drives[2].free) ts = {0.0};  // a force-driven slide's range is checked as it runs (check_state)
  if (m.slide.kind == ProfileKind::cycloidal)
    for (double t : {m.slide.begin, m.slide.begin + m.slide.time})
      if (t > 0.0 && t < m.duration) ts.push_back(t);
  for (double t : ts) {
    const double L = evaluate(m.slide, t).q;
    if (!(L > 0.0 && L < m.beam.length))
      throw LoadError(path, "free length leaves (0, " + Reader::fmt(m.beam.length) +
                                ") m: it is " + Reader::fmt(L) + " m at t = " + Reader::fmt(t) + " s");
  }
}

// Input outside what the model assumes is refused here, not found later as a
// blow-up: linear (small-deflection) beam theory, and a beam whose first
// bending frequency the integrators can follow in double precision.
void check_assumptions(const CaseDef& m) {
  const double L0 = evaluate(m.slide, 0.0).q;
  if (std::abs(m.initial_tip_deflection) > 0.1 * L0)
    throw LoadError("initial.tip_deflection", Reader::fmt(m.initial_tip_deflection) +
                                                  " m is beyond small deflection (more than 10% of the initial "
                                                  "free length " + Reader::fmt(L0) + " m)");
  // First cantilever frequency at the initial free length (beta L = 1.8751).
  const double w1 = 3.51602 * std::sqrt(m.beam.EI / m.beam.mass_per_length) / (L0 * L0);
  if (!(w1 >= 1e-6 && w1 <= 1e7))
    throw LoadError("beam.EI", "EI / mass_per_length gives a first bending frequency of " + Reader::fmt(w1) +
                                   " rad/s at the initial free length, outside [1e-6, 1e7] rad/s");
}

}  // namespace

void apply_overrides(json& j, const std::vector<std::string>& sets) {
  for (const std::string& s : sets) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0)
      throw LoadError("--set " + s, "expected KEY=VALUE");
    const std::string key = s.substr(0, eq), text = s.substr(eq + 1);
    // Bare words are strings: formulation=consistent. Parsed without
    // exceptions: a process's first throw costs about 0.2 ms (docs/performance-notes.md).
    json value = json::parse(text, nullptr, false);
    if (value.is_discarded()) value = text;
    if (value.is_object() || value.is_array())
      throw LoadError(key, "--set takes scalar values only");
    json* node = &j;
    std::string walked;
    std::size_t pos = 0;
    for (;;) {
      const auto dot = key.find('.', pos);
      const std::string part = key.substr(pos, dot == std::string::npos ? std::string::npos : dot - pos);
      if (part.empty()) throw LoadError(key, "empty key in --set path");
      walked = join(walked, part);
      if (!node->is_object()) throw LoadError(walked, "--set path goes through a non-object");
      if (dot == std::string::npos) {
        if (node->contains(part) && ((*node)[part].is_object() || (*node)[part].is_array()))
          throw LoadError(walked, "--set cannot replace an object or array");
        (*node)[part] = value;
        break;
      }
      node = &(*node)[part];
      if (node->is_null()) *node = json::object();
      pos = dot + 1;
    }
  }
}

namespace {

BeamDef read_beam(Reader b, Formulation form) {
  BeamDef d;
  d.length = b.positive("length");
  d.mass_per_length = b.positive("mass_per_length");
  d.EI = b.positive("EI");
  d.elements = b.integer_in("elements", 1, 4096);
  d.end_mass = b.nonnegative("end_mass", 0.0);
  const bool paper = form == Formulation::paper;
  d.transition = b.choice("transition_element", kTransitionNames,
                          paper ? TransitionElement::full_length : TransitionElement::free_segment);
  if (d.transition == TransitionElement::free_segment && paper)
    throw LoadError(b.path("transition_element"),
                    "free_segment is derived in the consistent (material) description; "
                    "use it with formulation \"consistent\"");
  d.discretisation = b.choice("discretisation", kDiscretisationNames, Discretisation::fe);
  if (d.discretisation == Discretisation::spectral && paper)
    throw LoadError(b.path("discretisation"),
                    "the spectral reference carries the consistent formulation only; "
                    "use it with formulation \"consistent\"");
  d.modes = b.integer_in("modes", 2, 200, d.modes);
  b.finish();
  return d;
}

HubDef read_hub(Reader h) {
  HubDef d;
  d.length = h.nonnegative("length");
  d.mass = h.nonnegative("mass", 0.0);
  d.inertia = h.nonnegative("inertia", 0.0);
  h.finish();
  return d;
}

ArmDef read_arm(Reader a) {
  ArmDef d;
  d.shoulder_length = a.nonnegative("shoulder_length", 0.0);
  d.shoulder_mass = a.nonnegative("shoulder_mass", 0.0);
  d.shoulder_inertia = a.nonnegative("shoulder_inertia", 0.0);
  a.finish();
  return d;
}

struct Joints {
  Profile theta1, theta2, slide;
  JointDrives drives;
};
Joints read_joints(Reader js) {
  Joints d;
  if (js.has("theta1")) d.theta1 = read_joint(js.object("theta1"), "torque", d.drives[0]);
  if (js.has("theta2")) d.theta2 = read_joint(js.object("theta2"), "torque", d.drives[1]);
  d.slide = read_joint(js.object("slide"), "force", d.drives[2]);
  js.finish();
  return d;
}

double read_initial(Reader i) {
  const double w0 = i.number("tip_deflection", 0.0);
  i.finish();
  return w0;
}

Eigen::Vector2d read_gravity(Reader& top) {
  const json* g = top.get("gravity", false);
  if (!g) return Eigen::Vector2d::Zero();
  if (!g->is_array() || g->size() != 2 || !(*g)[0].is_number() || !(*g)[1].is_number())
    throw LoadError("gravity", "expected an array of two numbers [gX, gY]");
  return {(*g)[0].get<double>(), (*g)[1].get<double>()};
}

double read_output_interval(Reader o) {
  const double dt = o.positive("interval", 0.01);
  o.finish();
  return dt;
}

// Resolves the defaults that depend on the element length l (docs/case-format.md).
SolverDef read_solver(Reader s, double l) {
  SolverDef sv;
  sv.method = s.choice("method", kMethodNames, sv.method);
  if (!has_integrator(sv.method))
    throw LoadError(s.path("method"), std::string(to_string(sv.method)) + " is not available in this build");
  sv.dt = s.positive("dt", sv.dt);
  sv.rtol = s.positive("rtol", sv.rtol);
  sv.atol = s.positive("atol", sv.atol);
  sv.rho_inf = s.number("rho_inf", sv.rho_inf);
  if (sv.rho_inf < 0.0 || sv.rho_inf > 1.0)
    throw LoadError(s.path("rho_inf"), "must be in [0, 1], got " + Reader::fmt(sv.rho_inf));
  const double release = s.nonnegative("release_length", 0.0);  // 0: default
  sv.release_length = release > 0.0 ? release : 1e-3 * l;
  if (sv.release_length >= l) throw LoadError(s.path("release_length"), "must be below the element length");
  const double qs = s.number("quasi_static_length", -1.0);  // < 0: default
  sv.quasi_static_length = qs >= 0.0 ? qs : 0.05 * l;
  const double qs_deploy = s.number("quasi_static_deploy_length", -1.0);  // < 0: default
  sv.quasi_static_deploy_length = qs_deploy >= 0.0 ? qs_deploy : 0.1 * sv.quasi_static_length;
  sv.stage_solve = s.choice("stage_solve", kStageSolveNames, sv.stage_solve);
  const long stages = s.integer("stages", sv.stages);
  if (stages < 1 || stages > 9 || stages % 2 == 0)
    throw LoadError(s.path("stages"), "must be 1, 3, 5, 7 or 9, got " + std::to_string(stages));
  sv.stages = static_cast<int>(stages);
  sv.h_min = s.positive("h_min", sv.h_min);
  sv.max_steps = s.integer("max_steps", sv.max_steps);
  if (sv.max_steps < 1) throw LoadError(s.path("max_steps"), "must be >= 1");
  sv.coupled = s.boolean("coupled", false);
  s.finish();
  return sv;
}

// Checks that span several keys, on the whole case.
void check_case(const CaseDef& c) {
  if (c.output_interval > c.duration) throw LoadError("output.interval", "must not exceed duration");
  // Every row is kept in memory until the run is complete (files are whole or absent).
  constexpr double kMaxRows = 1e7;
  if (c.duration / c.output_interval + 1 > kMaxRows)
    throw LoadError("output.interval", "gives " + Reader::fmt(std::floor(c.duration / c.output_interval) + 1) +
                                           " rows, more than the limit of 1e7 (raise it or shorten duration)");
  check_slide(c, "joints.slide");
  check_assumptions(c);
  const bool coupled = c.drives[0].free || c.drives[1].free || c.drives[2].free;
  if (coupled && c.beam.discretisation == Discretisation::spectral)
    throw LoadError("beam.discretisation", "the spectral reference is kinematically driven only (no free joints)");
  if (coupled && (c.solver.method == Method::cvode_bdf || c.solver.method == Method::cvode_adams))
    throw LoadError("solver.method", std::string("force-driven joints are integrated by radau9, radau5, "
                                                 "generalized_alpha or dopri5, not ") + to_string(c.solver.method));
  if (c.solver.coupled && (c.beam.discretisation == Discretisation::spectral || c.solver.method == Method::cvode_bdf ||
                           c.solver.method == Method::cvode_adams))
    throw LoadError("solver.coupled", "the coupled path is the FE model's by radau9, radau5, generalized_alpha or "
                                      "dopri5");
}

}  // namespace

Model model_from_json(const json& j, const std::string& default_name) {
  Reader top(j, "");
  // Read in the case file's order, so the first error reported is the first one met.
  std::string name = top.string("name", default_name);
  std::string description = top.string("description", "");
  const Formulation form = top.choice("formulation", kFormulationNames, Formulation::consistent);
  BeamDef beam = read_beam(top.object("beam"), form);
  HubDef hub = read_hub(top.object("hub"));
  ArmDef arm = read_arm(top.object("arm", false));
  Joints joints = read_joints(top.object("joints"));
  const double w0 = read_initial(top.object("initial", false));
  const Eigen::Vector2d g = read_gravity(top);
  const double duration = top.positive("duration");
  const double interval = read_output_interval(top.object("output", false));
  SolverDef solver = read_solver(top.object("solver", false), beam.length / beam.elements);
  top.finish();
  CaseDef c{.name = std::move(name), .description = std::move(description), .formulation = form,
            .beam = beam, .hub = hub, .arm = arm, .theta1 = joints.theta1, .theta2 = joints.theta2,
            .slide = joints.slide, .drives = joints.drives, .initial_tip_deflection = w0, .gravity = g, .duration = duration,
            .output_interval = interval, .solver = solver,
            .source = std::make_shared<const json>(j)};
  check_case(c);
  return Model(std::move(c));
}

Model vary(const Model& m, const std::vector<std::string>& sets) {
  assert(m.source);
  json j = *m.source;
  apply_overrides(j, sets);
  return model_from_json(j, m.name);
}

std::string setting(const std::string& key, double value) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", value);
  return key + "=" + buf;
}

namespace {

// Where the first number beyond a double is in JSON `text` (already parsed up
// to it): its key path (beam.EI, axes[0]) and line and column, for the
// message nlohmann's out_of_range lacks. Empty when there is none.
std::string overflow_at(const std::string& text) {
  struct Level {
    bool object;
    std::string key;
    long index = 0;
  };
  std::vector<Level> stack;
  std::string last_string;
  bool expect_key = false;
  long line = 1, col = 1;
  auto where = [&] {
    std::string p;
    for (const Level& l : stack) p = l.object ? join(p, l.key) : p + "[" + std::to_string(l.index) + "]";
    return p;
  };
  for (std::size_t i = 0; i < text.size(); ++i, ++col) {
    const char c = text[i];
    if (c == '\n') { ++line, col = 0; continue; }
    if (c == '"') {  // a string: a key when one is expected
      std::string str;
      for (++i, ++col; i < text.size() && text[i] != '"'; ++i, ++col) {
        if (text[i] == '\\') ++i, ++col;
        str += text[i];
      }
      if (expect_key && !stack.empty()) stack.back().key = str, expect_key = false;
      last_string = str;
    } else if (c == '{' || c == '[') {
      stack.push_back(Level{c == '{', "", 0});
      expect_key = c == '{';
    } else if (c == '}' || c == ']') {
      if (!stack.empty()) stack.pop_back();
    } else if (c == ',') {
      if (!stack.empty()) stack.back().object ? void(expect_key = true) : void(++stack.back().index);
    } else if (c == '-' || (c >= '0' && c <= '9')) {
      std::size_t e = i;
      while (e < text.size() && std::strchr("+-.eE0123456789", text[e])) ++e;
      const std::string token = text.substr(i, e - i);
      if (std::isinf(std::strtod(token.c_str(), nullptr)))
        return (where().empty() ? std::string("case") : where()) + ": " + token + " is beyond a double (line " +
               std::to_string(line) + ", column " + std::to_string(col) + ")";
      col += static_cast<long>(e - i) - 1, i = e - 1;
    }
  }
  return "";
}

}  // namespace

Model load_case(const std::string& path, const std::vector<std::string>& sets) {
  std::ifstream in(path);
  if (!in) throw LoadError("", "cannot read case file " + path);
  std::ostringstream buf;
  buf << in.rdbuf();
  const std::string text = buf.str();
  json j;
  try {
    j = json::parse(text);
  } catch (const json::out_of_range& e) {  // a number beyond a double: named as every other bad value
    const std::string at = overflow_at(text);
    if (at.empty()) throw LoadError("", "malformed JSON in " + path + ": " + e.what());
    const std::size_t colon = at.find(": ");
    throw LoadError(at.substr(0, colon), at.substr(colon + 2) + " in " + path);
  } catch (const json::exception& e) {  // parse_error: its line and column are in the message
    throw LoadError("", "malformed JSON in " + path + ": " + e.what());
  }
  apply_overrides(j, sets);
  return model_from_json(j, std::filesystem::path(path).stem().string());
}

}  // namespace slidelink
