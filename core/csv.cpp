#include "core/csv.hpp"

#include <charconv>
#include <cstdio>

#include "core/assemble.hpp"
#include "core/atomic_file.hpp"

namespace slidelink {

const char* CsvTrace::header() {
  return "t,free_length,tip_deflection,transition_element,transition_free_length,theta1,theta2,"
         "theta,hub_x,hub_y,tip_x,tip_y,tip_slope,elastic_energy,exit_axial_force,torque1,torque2,slide_force,"
         "energy,joint_work\n";
}

CsvTrace::CsvTrace(const Model& m) : m_(m), text_(header()) {
  text_.reserve(static_cast<size_t>(m.duration / m.output_interval + 2) * 280);
}

namespace {

// printf's %.10g and %.10e through std::to_chars: the same text, several
// times faster (the formatting was the CSV run's largest cost outside the
// simulation: docs/performance-notes.md).
struct Row {
  char buf[640];
  char* p = buf;
  void num(double x, std::chars_format f) {
    p = std::to_chars(p, buf + sizeof buf, x, f, 10).ptr;
    *p++ = ',';
  }
  void g(double x) { num(x, std::chars_format::general); }
  void e(double x) { num(x, std::chars_format::scientific); }
  void i(int x) {
    p = std::to_chars(p, buf + sizeof buf, x).ptr;
    *p++ = ',';
  }
};

}  // namespace

void CsvTrace::add(const Sample& s) {
  const Kinematics& k = *s.kin;
  const double L = k.L.q;
  const Eigen::Vector2d tip = k.o + (m_.hub.length + L) * k.e1 + s.tip_deflection * k.e2;
  const int tr = s.mesh ? s.mesh->transition : -1;
  Row r;
  r.g(s.t), r.g(L), r.e(s.tip_deflection), r.i(tr + 1), r.g(tr >= 0 ? s.mesh->transition_free : 0.0);
  r.g(k.theta1.q), r.g(k.theta2.q), r.g(k.theta), r.g(k.o.x()), r.g(k.o.y()), r.g(tip.x()), r.g(tip.y());
  r.e(s.tip_slope), r.e(s.elastic_energy), r.e(exit_axial_load(m_, k).tension);
  r.e(s.joints.torque1), r.e(s.joints.torque2), r.e(s.joints.slide_force), r.e(s.energy), r.e(s.joint_work);
  r.p[-1] = '\n';
  text_.append(r.buf, static_cast<size_t>(r.p - r.buf));
  ++rows_;
}

void write_file_atomic(const std::string& path, const std::string& text) {
  if (path == "-") {
    std::fwrite(text.data(), 1, text.size(), stdout);
    return;
  }
  AtomicFile f(path);
  std::fwrite(text.data(), 1, text.size(), f.get());
  f.commit();
}

}  // namespace slidelink
