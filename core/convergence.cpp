#include "core/convergence.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <stdexcept>

#include "core/integrator.hpp"
#include "core/load.hpp"

namespace slidelink {

double cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double clamp_order(double p) { return std::isfinite(p) ? std::clamp(p, 0.5, 6.0) : kNaN; }

bool is_adaptive(Method m) { return m != Method::generalized_alpha; }

}  // namespace

ErrorMetrics error_metrics(const std::vector<double>& a, const std::vector<double>& ref) {
  if (a.size() != ref.size())
    throw std::invalid_argument("error_metrics: traces differ in length (" + std::to_string(a.size()) +
                                " vs " + std::to_string(ref.size()) + " samples)");
  if (a.empty()) throw std::invalid_argument("error_metrics: empty trace");
  ErrorMetrics e;
  double ss = 0.0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double d = a[i] - ref[i];
    e.max_abs = std::max(e.max_abs, std::abs(d));
    e.peak_ref = std::max(e.peak_ref, std::abs(ref[i]));
    ss += d * d;
  }
  e.rms = std::sqrt(ss / static_cast<double>(a.size()));
  return e;
}

double observed_order(double e_coarse, double e_fine, double ratio) {
  if (!(e_coarse > 0.0) || !(e_fine > 0.0) || !(ratio > 1.0) || !std::isfinite(e_coarse) ||
      !std::isfinite(e_fine))
    return kNaN;
  return std::log(e_coarse / e_fine) / std::log(ratio);
}

double fitted_order(const std::vector<double>& h, const std::vector<double>& e) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int k = 0;
  for (size_t i = 0; i < std::min(h.size(), e.size()); ++i) {
    if (!(e[i] > 0.0) || !(h[i] > 0.0) || !std::isfinite(e[i])) continue;
    const double x = std::log(h[i]), y = std::log(e[i]);
    sx += x, sy += y, sxx += x * x, sxy += x * y, ++k;
  }
  if (k < 2) return kNaN;
  const double den = k * sxx - sx * sx;
  return den > 0.0 ? (k * sxy - sx * sy) / den : kNaN;
}

double richardson_error_fine(double d, double p, double ratio) {
  if (!std::isfinite(p) || !(p > 0.0)) return kNaN;
  return d / (std::pow(ratio, p) - 1.0);
}

double richardson_error_coarse(double d, double p, double ratio) {
  if (!std::isfinite(p) || !(p > 0.0)) return kNaN;
  const double rp = std::pow(ratio, p);
  return d * rp / (rp - 1.0);
}

std::vector<double> richardson_extrapolate(const std::vector<double>& coarse,
                                           const std::vector<double>& fine, double p, double ratio) {
  if (coarse.size() != fine.size()) throw std::invalid_argument("richardson_extrapolate: sizes differ");
  const double c = 1.0 / (std::pow(ratio, p) - 1.0);
  std::vector<double> out(fine.size());
  for (size_t i = 0; i < fine.size(); ++i) out[i] = fine[i] + (fine[i] - coarse[i]) * c;
  return out;
}

double TipTrace::peak() const {
  double p = 0.0;
  for (double w : tip) p = std::max(p, std::abs(w));
  return p;
}

namespace {
template <class Run>
TipTrace trace_with(const Model& m, double interval, Run run, const std::function<void(double)>* at = nullptr) {
  TipTrace tr;
  const size_t n = static_cast<size_t>(std::floor(m.duration / interval + 1e-9)) + 1;
  tr.t.reserve(n);
  tr.tip.reserve(n);
  for (auto& c : tr.joints) c.reserve(n);
  const double t0 = cpu_ms();
  tr.result = run([&](const Sample& s) {
    tr.t.push_back(s.t);
    tr.tip.push_back(s.tip_deflection);
    tr.joints[0].push_back(s.joints.torque1);
    tr.joints[1].push_back(s.joints.torque2);
    tr.joints[2].push_back(s.joints.slide_force);
    if (at) (*at)(s.t);
  });
  tr.cpu_ms = cpu_ms() - t0;
  return tr;
}

// A study's runs in order, each weighted by its expected cost: turns a run's
// simulated time into the study's progress.
class StudyTicker {
 public:
  StudyTicker(const StudyProgress& p, std::vector<double> weights) : p_(p), w_(std::move(weights)) {
    for (double w : w_) total_ += w;
  }
  TipTrace run(const Model& m, double interval) {
    if (!p_) return tip_trace(m, interval);
    const std::size_t k = std::min(next_, w_.size() - 1);
    const std::function<void(double)> at = [&](double t) {
      const double f = m.duration > 0 ? std::clamp(t / m.duration, 0.0, 1.0) : 1.0;
      p_(static_cast<double>(k) + f, static_cast<int>(w_.size()), (done_ + w_[k] * f) / total_);
    };
    TipTrace tr = tip_trace(m, interval, at);
    done_ += w_[k];
    ++next_;
    return tr;
  }

 private:
  const StudyProgress& p_;
  std::vector<double> w_;
  double total_ = 0.0, done_ = 0.0;
  std::size_t next_ = 0;
};
}  // namespace

TipTrace tip_trace(const Model& m, double interval) {
  return trace_with(m, interval, [&](const Observer& o) { return simulate(m, interval, o); });
}

TipTrace tip_trace(const Model& m, double interval, const std::function<void(double t)>& at_sample) {
  return trace_with(m, interval, [&](const Observer& o) { return simulate(m, interval, o); }, &at_sample);
}

TipTrace tip_trace(const Model& m, double interval, Integrator& integ) {
  return trace_with(m, interval, [&](const Observer& o) { return simulate(m, interval, o, integ); });
}

Model with_elements(const Model& m, int n) { return vary(m, {"beam.elements=" + std::to_string(n)}); }

MeshStudy mesh_study(const std::function<Model(int)>& model_at, const std::vector<int>& elements,
                     double interval, const TipTrace* reference, const StudyProgress& progress) {
  MeshStudy st;
  for (size_t k = 0; k < elements.size(); ++k)
    if (k > 0 && elements[k] <= elements[k - 1])
      throw std::invalid_argument("mesh_study: element counts must increase");
  // Expected cost of level n: about n + 8 (generalized-alpha at a fixed dt has a
  // per-step overhead worth ~8 elements: fig11 at n = 4..64 took 217, 287, 420, 700, 1268 ms).
  std::vector<double> weights;
  for (int n : elements) weights.push_back(n + 8.0);
  StudyTicker ticker(progress, weights);
  for (int n : elements) {
    MeshLevel lv;
    lv.elements = n;
    lv.trace = ticker.run(model_at(n), interval);
    if (!lv.trace.result.ok) {
      st.ok = false;
      st.failure = "n = " + std::to_string(n) + ": " + lv.trace.result.failure;
      return st;
    }
    st.levels.push_back(std::move(lv));
  }
  auto& L = st.levels;
  const size_t K = L.size();
  if (K == 0) return st;
  st.peak = L.back().trace.peak();
  auto ratio = [&](size_t k) { return static_cast<double>(L[k + 1].elements) / L[k].elements; };
  for (size_t k = 0; k < K; ++k) {
    L[k].vs_finest = error_metrics(L[k].trace.tip, L.back().trace.tip);
    if (k + 1 < K) {
      const ErrorMetrics d = error_metrics(L[k].trace.tip, L[k + 1].trace.tip);
      L[k].diff_next_max = d.max_abs;
      L[k].diff_next_rms = d.rms;
    }
  }
  for (size_t k = 0; k < K; ++k) {
    L[k].order_ref_max = L[k].order_ref_rms = kNaN;
    if (!reference) continue;
    L[k].vs_reference = error_metrics(L[k].trace.tip, reference->tip);
    if (k > 0) {
      L[k].order_ref_max = observed_order(L[k - 1].vs_reference.max_abs, L[k].vs_reference.max_abs, ratio(k - 1));
      L[k].order_ref_rms = observed_order(L[k - 1].vs_reference.rms, L[k].vs_reference.rms, ratio(k - 1));
    }
  }
  for (size_t k = 0; k < K; ++k) {
    L[k].order_max = L[k].order_rms = kNaN;
    L[k].richardson_max = L[k].richardson_rms = kNaN;
    if (k + 2 < K) {
      L[k].order_max = observed_order(L[k].diff_next_max, L[k + 1].diff_next_max, ratio(k));
      L[k].order_rms = observed_order(L[k].diff_next_rms, L[k + 1].diff_next_rms, ratio(k));
    }
  }
  for (size_t k = 0; k + 1 < K; ++k) {
    // Order from (previous, this, next) when there is a previous level.
    const MeshLevel& src = k > 0 ? L[k - 1] : L[k];
    L[k].richardson_max = richardson_error_coarse(L[k].diff_next_max, clamp_order(src.order_max), ratio(k));
    L[k].richardson_rms = richardson_error_coarse(L[k].diff_next_rms, clamp_order(src.order_rms), ratio(k));
  }
  st.remaining_max = st.remaining_rms = st.order_last = kNaN;
  if (K >= 3) {
    st.order_last = clamp_order(L[K - 3].order_max);
    st.remaining_max = richardson_error_fine(L[K - 2].diff_next_max, st.order_last, ratio(K - 2));
    st.remaining_rms = richardson_error_fine(L[K - 2].diff_next_rms, clamp_order(L[K - 3].order_rms), ratio(K - 2));
  }
  return st;
}

ErrorEstimate estimate_errors(const Model& m, const StudyProgress& progress) {
  ErrorEstimate e;
  const double dt_out = m.output_interval;
  // Expected costs: the run, dt/2 and dt/4 (or one run at rtol/100), 2n and 4n.
  StudyTicker ticker(progress, is_adaptive(m.solver.method) ? std::vector<double>{1, 3, 2, 4}
                                                             : std::vector<double>{1, 2, 4, 2, 4});
  const TipTrace run = ticker.run(m, dt_out);
  e.run_cpu_ms = run.cpu_ms;
  if (!run.result.ok) {
    e.ok = false;
    e.failure = "the run itself: " + run.result.failure;
    return e;
  }
  e.peak = run.peak();
  for (int j = 0; j < 3; ++j) {
    for (double x : run.joints[j]) e.joints[j].peak = std::max(e.joints[j].peak, std::abs(x));
    if (!(e.joints[j].peak > 0.0)) e.joints[j].peak = 1.0;  // a column of zeros: absolute errors
  }
  auto extra = [&](const Model& v, const char* what, TipTrace& out) {
    out = ticker.run(v, dt_out);
    e.estimate_cpu_ms += out.cpu_ms;
    if (!out.result.ok) {
      e.ok = false;
      e.failure = std::string(what) + ": " + out.result.failure;
    }
    return out.result.ok;
  };

  // Time integration at the same n.
  char buf[160];
  if (!is_adaptive(m.solver.method)) {
    const Model h2 = vary(m, {setting("solver.dt", m.solver.dt / 2)});
    const Model h4 = vary(m, {setting("solver.dt", m.solver.dt / 4)});
    TipTrace a, b;
    if (!extra(h2, "time estimate at dt/2", a) || !extra(h4, "time estimate at dt/4", b)) return e;
    const ErrorMetrics d1 = error_metrics(run.tip, a.tip), d2 = error_metrics(a.tip, b.tip);
    e.time_order = observed_order(d1.max_abs, d2.max_abs, 2.0);
    const double p = clamp_order(e.time_order);
    const double p_use = std::isfinite(p) ? p : 2.0;  // identical traces: nominal order
    e.time_max = richardson_error_coarse(d1.max_abs, p_use);
    e.time_rms = richardson_error_coarse(d1.rms, p_use);
    for (int j = 0; j < 3; ++j) {  // the forces at the tip's observed order
      const ErrorMetrics f = error_metrics(run.joints[j], a.joints[j]);
      e.joints[j].time_max = richardson_error_coarse(f.max_abs, p_use) / e.joints[j].peak;
      e.joints[j].time_rms = richardson_error_coarse(f.rms, p_use) / e.joints[j].peak;
    }
    std::snprintf(buf, sizeof buf, "Richardson from dt, dt/2, dt/4 (dt = %g s)", m.solver.dt);
  } else {
    const Model tight =
        vary(m, {setting("solver.rtol", m.solver.rtol / 100), setting("solver.atol", m.solver.atol / 100)});
    TipTrace a;
    if (!extra(tight, "time estimate at rtol/100", a)) return e;
    const ErrorMetrics d = error_metrics(run.tip, a.tip);
    e.time_order = kNaN;
    e.time_max = d.max_abs;
    e.time_rms = d.rms;
    for (int j = 0; j < 3; ++j) {
      const ErrorMetrics f = error_metrics(run.joints[j], a.joints[j]);
      e.joints[j].time_max = f.max_abs / e.joints[j].peak, e.joints[j].time_rms = f.rms / e.joints[j].peak;
    }
    std::snprintf(buf, sizeof buf, "against rtol/100, atol/100 (rtol = %g, atol = %g)", m.solver.rtol,
                  m.solver.atol);
  }
  e.time_method = buf;

  // Discretisation: same solver settings at 2n and 4n.
  TipTrace s2, s4;
  const int n = m.beam.elements;
  if (!extra(with_elements(m, 2 * n), "space estimate at 2n", s2) ||
      !extra(with_elements(m, 4 * n), "space estimate at 4n", s4))
    return e;
  const ErrorMetrics d1 = error_metrics(run.tip, s2.tip), d2 = error_metrics(s2.tip, s4.tip);
  e.space_order = observed_order(d1.max_abs, d2.max_abs, 2.0);
  const double p = clamp_order(e.space_order);
  const double p_use = std::isfinite(p) ? p : 4.0;  // identical traces: Hermite cubic nominal
  e.space_max = richardson_error_coarse(d1.max_abs, p_use);
  const double p_rms = clamp_order(observed_order(d1.rms, d2.rms, 2.0));
  e.space_rms = richardson_error_coarse(d1.rms, std::isfinite(p_rms) ? p_rms : p_use);
  for (int j = 0; j < 3; ++j) {  // each column at its own observed order (mesh events make it low)
    const ErrorMetrics f1 = error_metrics(run.joints[j], s2.joints[j]), f2 = error_metrics(s2.joints[j], s4.joints[j]);
    const double pj = clamp_order(observed_order(f1.rms, f2.rms, 2.0));
    const double pu = std::isfinite(pj) ? pj : p_use;
    e.joints[j].space_max = richardson_error_coarse(f1.max_abs, pu) / e.joints[j].peak;
    e.joints[j].space_rms = richardson_error_coarse(f1.rms, pu) / e.joints[j].peak;
  }
  return e;
}

std::string describe(const ErrorEstimate& e) {
  auto order = [](double p) {
    if (!std::isfinite(p)) return std::string("-");
    char b[24];
    std::snprintf(b, sizeof b, "%.3g", p);
    return std::string(b);
  };
  char buf[1280];
  if (!e.ok) {
    std::snprintf(buf, sizeof buf, "error estimate failed: %s\n", e.failure.c_str());
    return buf;
  }
  const double pk = e.peak > 0 ? e.peak : 1.0;
  std::snprintf(buf, sizeof buf,
                "error estimate (peak |tip| %.6g m):\n"
                "  time integration  max %.3e m (%.3e of peak), rms %.3e m; observed order %s; %s\n"
                "  discretisation    max %.3e m (%.3e of peak), rms %.3e m; observed order %s (n, 2n, 4n)\n"
                "  cost: run %.3g ms CPU, estimate %.3g ms CPU (%.1fx)\n",
                e.peak, e.time_max, e.time_max / pk, e.time_rms, order(e.time_order).c_str(), e.time_method.c_str(),
                e.space_max, e.space_max / pk, e.space_rms, order(e.space_order).c_str(), e.run_cpu_ms,
                e.estimate_cpu_ms, e.run_cpu_ms > 0 ? e.estimate_cpu_ms / e.run_cpu_ms : 0.0);
  std::string out = buf;
  const char* names[3] = {"torque1", "torque2", "slide_force"};
  const char* units[3] = {"N m", "N m", "N"};
  out += "  joint forces (of each column's peak: time rms/max, discretisation rms/max):\n";
  for (int j = 0; j < 3; ++j) {
    const auto& c = e.joints[j];
    std::snprintf(buf, sizeof buf, "    %-12s peak %.4g %s: time %.2e / %.2e, discretisation %.2e / %.2e\n", names[j],
                  c.peak, units[j], c.time_rms, c.time_max, c.space_rms, c.space_max);
    out += buf;
  }
  return out;
}

}  // namespace slidelink
