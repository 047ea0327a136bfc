#include "sweep/spec.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>

namespace slidelink::sweep {

using json = nlohmann::json;

namespace {

std::string join(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }

std::string type_name(const json& v) { return v.type_name(); }

// A LoadError's message without its "path: " prefix.
std::string message_of(const LoadError& e) {
  const std::string w = e.what();
  const std::size_t n = (e.path().empty() ? std::string("case") : e.path()).size() + 2;
  return w.size() > n ? w.substr(n) : w;
}

bool is_scalar(const json& v) { return v.is_number() || v.is_string() || v.is_boolean(); }

// What a sweep file may say at the top level.
const std::set<std::string> kSpecKeys{"description", "base", "combine", "axes", "error_estimate"};
const std::set<std::string> kAxisKeys{"key", "values", "from", "to", "count", "scale"};

double number_at(const json& o, const std::string& key, const std::string& path) {
  const auto it = o.find(key);
  if (it == o.end()) throw SpecError(join(path, key), "required key is missing");
  if (!it->is_number()) throw SpecError(join(path, key), "expected a number, got " + type_name(*it));
  const double x = it->get<double>();
  if (!std::isfinite(x)) throw SpecError(join(path, key), "must be finite");
  return x;
}

Axis read_axis(const json& a, const std::string& path) {
  if (!a.is_object()) throw SpecError(path, "expected an object {\"key\", \"values\" | \"from\", \"to\", \"count\"}, got " + type_name(a));
  for (auto it = a.begin(); it != a.end(); ++it)
    if (!kAxisKeys.count(it.key())) throw SpecError(join(path, it.key()), "unknown key");
  Axis ax;
  const auto k = a.find("key");
  if (k == a.end()) throw SpecError(join(path, "key"), "required key is missing");
  if (!k->is_string() || k->get<std::string>().empty())
    throw SpecError(join(path, "key"), "expected a dotted case key such as \"joints.slide.rate\"");
  ax.key = k->get<std::string>();
  const bool list = a.contains("values");
  const bool range = a.contains("from") || a.contains("to") || a.contains("count") || a.contains("scale");
  if (list == range)
    throw SpecError(path, list ? "give either \"values\" or \"from\", \"to\", \"count\", not both"
                               : "needs \"values\" or \"from\", \"to\", \"count\"");
  if (list) {
    const json& v = a["values"];
    if (!v.is_array() || v.empty())
      throw SpecError(join(path, "values"), "expected a non-empty list of values, got " + type_name(v));
    for (std::size_t i = 0; i < v.size(); ++i) {
      const std::string vp = join(join(path, "values"), std::to_string(i));
      if (!is_scalar(v[i])) throw SpecError(vp, "expected a number, string or boolean, got " + type_name(v[i]));
      if (v[i].is_number_float() && !std::isfinite(v[i].get<double>())) throw SpecError(vp, "must be finite");
      for (std::size_t j = 0; j < i; ++j)
        if (v[j] == v[i]) throw SpecError(vp, "value " + value_text(v[i]) + " is already the axis' value " + std::to_string(j));
      ax.values.push_back(v[i]);
    }
    return ax;
  }
  const double from = number_at(a, "from", path), to = number_at(a, "to", path);
  const auto c = a.find("count");
  if (c == a.end()) throw SpecError(join(path, "count"), "required key is missing");
  if (!c->is_number_integer() || c->get<long>() < 1 || c->get<long>() > kMaxRuns)
    throw SpecError(join(path, "count"), "expected an integer in [1, " + std::to_string(kMaxRuns) + "]");
  const int count = static_cast<int>(c->get<long>());
  bool log = false;
  if (const auto s = a.find("scale"); s != a.end()) {
    if (!s->is_string() || (*s != "linear" && *s != "log"))
      throw SpecError(join(path, "scale"), "expected \"linear\" or \"log\"");
    log = *s == "log";
  }
  if (log && !(from > 0 && to > 0)) throw SpecError(join(path, "scale"), "\"log\" needs from > 0 and to > 0");
  if (count > 1 && from == to) throw SpecError(join(path, "to"), "equals \"from\": every value would be the same");
  ax.values = range_values(from, to, count, log);
  for (std::size_t i = 1; i < ax.values.size(); ++i)  // rounding to 12 digits merged two points
    if (ax.values[i] == ax.values[i - 1])
      throw SpecError(join(path, "count"), "too many points: values " + std::to_string(i - 1) + " and " +
                                               std::to_string(i) + " agree to 12 digits");
  return ax;
}

// --set on the sweep file: top-level keys and axes.I.FIELD; the rest go to the base case.
void apply_spec_sets(json& spec, const std::vector<std::string>& sets, std::vector<std::string>& base_sets) {
  for (const std::string& s : sets) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0) throw SpecError("--set " + s, "expected KEY=VALUE");
    const std::string key = s.substr(0, eq), text = s.substr(eq + 1);
    json value = json::parse(text, nullptr, false);
    if (value.is_discarded()) value = text;
    if (key.rfind("base.", 0) == 0) {
      base_sets.push_back(s.substr(5));
      continue;
    }
    if (key == "combine" || key == "error_estimate" || key == "description") {
      spec[key] = value;
      continue;
    }
    if (key.rfind("axes.", 0) == 0) {
      const auto dot = key.find('.', 5);
      const std::string idx = key.substr(5, dot == std::string::npos ? std::string::npos : dot - 5);
      if (dot == std::string::npos || idx.empty() || idx.find_first_not_of("0123456789") != std::string::npos)
        throw SpecError(key, "expected axes.I.FIELD (I from 0)");
      const std::size_t i = std::stoul(idx);
      if (!spec.contains("axes") || !spec["axes"].is_array() || i >= spec["axes"].size())
        throw SpecError(key, "the sweep file has no axis " + idx);
      const std::string field = key.substr(dot + 1);
      if (!kAxisKeys.count(field)) throw SpecError(key, "unknown axis key");
      json& ax = spec["axes"][i];
      if (!ax.is_object()) throw SpecError(key, "axis " + idx + " is not an object");
      // A list replaces a range and the other way round.
      if (field == "values") {
        for (const char* f : {"from", "to", "count", "scale"}) ax.erase(f);
      } else if (field != "key") {
        ax.erase("values");
      }
      ax[field] = value;
      continue;
    }
    if (value.is_object() || value.is_array()) throw SpecError(key, "--set takes scalar values only");
    base_sets.push_back(s);
  }
}

json read_json_file(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw SpecError(what, "cannot read " + path);
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw SpecError(what, "malformed JSON in " + path + ": " + e.what());
  }
}

}  // namespace

std::string case_hash(const json& j) {
  const std::string s = j.dump();
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::vector<json> range_values(double from, double to, int count, bool log) {
  std::vector<json> out;
  for (int i = 0; i < count; ++i) {
    const double f = count == 1 ? 0.0 : static_cast<double>(i) / (count - 1);
    double v = i == count - 1 && count > 1 ? to : log ? from * std::pow(to / from, f) : from + (to - from) * f;
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.12g", v);
    v = std::strtod(buf, nullptr);
    if (v == std::round(v) && std::abs(v) < 9e15)
      out.emplace_back(static_cast<long long>(v));
    else
      out.emplace_back(v);
  }
  return out;
}

std::string value_text(const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

Plan expand(json spec, const std::string& base_dir, const std::string& default_name,
            const std::vector<std::string>& sets) {
  if (!spec.is_object()) throw SpecError("", "a sweep file is an object {\"base\", \"axes\", ...}");
  std::vector<std::string> base_sets;
  apply_spec_sets(spec, sets, base_sets);
  for (auto it = spec.begin(); it != spec.end(); ++it)
    if (!kSpecKeys.count(it.key())) throw SpecError(it.key(), "unknown key (a sweep file has base, axes, combine, error_estimate, description)");
  Plan plan;
  if (const auto d = spec.find("description"); d != spec.end()) {
    if (!d->is_string()) throw SpecError("description", "expected a string");
    plan.description = *d;
  }
  if (const auto c = spec.find("combine"); c != spec.end()) {
    if (!c->is_string() || (*c != "grid" && *c != "zip")) throw SpecError("combine", "expected \"grid\" or \"zip\"");
    plan.zip = *c == "zip";
  }
  if (const auto e = spec.find("error_estimate"); e != spec.end()) {
    if (!e->is_boolean()) throw SpecError("error_estimate", "expected true or false");
    plan.error_estimate = *e;
  }

  // The base case: a path relative to the sweep file, or inline.
  const auto b = spec.find("base");
  if (b == spec.end()) throw SpecError("base", "required key is missing (a case file's path, or a case)");
  json base;
  std::string name = default_name;
  if (b->is_string()) {
    std::filesystem::path p(b->get<std::string>());
    if (p.is_relative() && !base_dir.empty()) p = std::filesystem::path(base_dir) / p;
    base = read_json_file(p.string(), "base");
    name = p.stem().string();
  } else if (b->is_object()) {
    base = *b;
  } else {
    throw SpecError("base", "expected a case file's path or a case object, got " + type_name(*b));
  }
  if (!base.contains("name")) base["name"] = name;
  try {
    apply_overrides(base, base_sets);
  } catch (const LoadError& e) {
    throw SpecError(e.path().rfind("--set", 0) == 0 ? e.path() : "base." + e.path(),
                    message_of(e));
  }
  if (base["name"].is_string()) plan.name = base["name"].get<std::string>();

  // Axes.
  const auto a = spec.find("axes");
  if (a == spec.end()) throw SpecError("axes", "required key is missing (a list of {\"key\", \"values\"})");
  if (!a->is_array()) throw SpecError("axes", "expected a list of axes, got " + type_name(*a));
  // No axis is no sweep: the base alone is `slidelink run`'s.
  if (a->empty()) throw SpecError("axes", "is empty: a sweep needs at least one axis {\"key\", \"values\"} (one case: slidelink run)");
  for (std::size_t i = 0; i < a->size(); ++i) {
    Axis ax = read_axis((*a)[i], "axes." + std::to_string(i));
    for (const Axis& o : plan.axes)
      if (o.key == ax.key) throw SpecError("axes." + std::to_string(i) + ".key", "\"" + ax.key + "\" is already an axis");
    for (const std::string& s : base_sets)
      if (s.substr(0, s.find('=')) == ax.key)
        throw SpecError("axes." + std::to_string(i) + ".key", "\"" + ax.key + "\" is set by --set too");
    plan.axes.push_back(std::move(ax));
  }
  long total = 1;
  for (std::size_t i = 0; i < plan.axes.size(); ++i) {
    const long n = static_cast<long>(plan.axes[i].values.size());
    if (plan.zip) {
      if (i > 0 && n != total)
        throw SpecError("axes." + std::to_string(i), "has " + std::to_string(n) + " values, axis 0 " +
                                                          std::to_string(total) + " (\"combine\": \"zip\" pairs them one to one)");
      total = n;
    } else {
      if (total > kMaxRuns / n) throw SpecError("axes", "more than " + std::to_string(kMaxRuns) + " runs");
      total *= n;
    }
  }

  // Every run's case, compiled: one bad combination fails the sweep before any run.
  std::set<std::string> ids;
  plan.runs.reserve(static_cast<std::size_t>(total));
  for (long r = 0; r < total; ++r) {
    Run run;
    run.index = static_cast<int>(r);
    std::vector<std::string> axis_sets;
    long rest = r;
    run.values.resize(plan.axes.size());
    for (std::size_t k = plan.axes.size(); k-- > 0;) {
      const Axis& ax = plan.axes[k];
      const long n = static_cast<long>(ax.values.size());
      run.values[k] = ax.values[static_cast<std::size_t>(plan.zip ? r : rest % n)];
      rest /= plan.zip ? 1 : n;
    }
    std::string label;
    for (std::size_t k = 0; k < plan.axes.size(); ++k) {
      const std::string kv = plan.axes[k].key + "=" + value_text(run.values[k]);
      label += (k ? ", " : "") + kv;
      // Strings set as strings, whatever they look like ("1" stays text).
      axis_sets.push_back(run.values[k].is_string() ? plan.axes[k].key + "=" + json(run.values[k]).dump() : kv);
    }
    run.case_json = base;
    try {
      apply_overrides(run.case_json, axis_sets);
      (void)model_from_json(run.case_json, plan.name);
    } catch (const LoadError& e) {
      throw SpecError("run " + std::to_string(r) + " of " + std::to_string(total) + " (" + label + "): " + e.path(),
                      message_of(e));
    }
    run.id = case_hash(run.case_json);
    if (!ids.insert(run.id).second)
      throw SpecError("run " + std::to_string(r) + " (" + label + ")", "the same case as an earlier run");
    plan.runs.push_back(std::move(run));
  }
  return plan;
}

Plan load_plan(const std::string& path, const std::vector<std::string>& sets) {
  json spec = read_json_file(path, "");
  const std::filesystem::path p(path);
  return expand(std::move(spec), p.parent_path().string(), p.stem().string(), sets);
}

}  // namespace slidelink::sweep
