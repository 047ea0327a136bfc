#include "core/csv.hpp"

#include <cstdio>

#include "core/assemble.hpp"
#include "core/atomic_file.hpp"

namespace slidelink {

const char* CsvTrace::header() {
  return "t,free_length,tip_deflection,transition_element,transition_free_length,theta1,theta2,"
         "theta,hub_x,hub_y,tip_x,tip_y,tip_slope,elastic_energy,exit_axial_force\n";
}

CsvTrace::CsvTrace(const Model& m) : m_(m), text_(header()) {
  text_.reserve(static_cast<size_t>(m.duration / m.output_interval + 2) * 200);
}

void CsvTrace::add(const Sample& s) {
  const Kinematics& k = *s.kin;
  const double w = s.tip_deflection, slope = s.tip_slope;
  const double L = k.L.q;
  const Eigen::Vector2d tip = k.o + (m_.hub.length + L) * k.e1 + w * k.e2;
  const int tr = s.mesh ? s.mesh->transition : -1;
  char buf[640];
  const int len = std::snprintf(
      buf, sizeof buf, "%.10g,%.10g,%.10e,%d,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10e,%.10e,%.10e\n",
      s.t, L, w, tr + 1, tr >= 0 ? s.mesh->transition_free : 0.0, k.theta1.q, k.theta2.q,
      k.theta, k.o.x(), k.o.y(), tip.x(), tip.y(), slope,
      s.elastic_energy, exit_axial_load(m_, k).tension);
  text_.append(buf, static_cast<size_t>(len));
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
