#pragma once
// Running a case with the spectral reference (beam.discretisation "spectral"):
// the same RunResult and the same samples as the FE model (q, qd and mesh are
// null; the tip, slope, energy and joint-force fields carry the answer).

#include "core/simulate.hpp"

namespace slidelink::spectral {

RunResult simulate(const Model& m, double sample_interval, const Observer& observe);

}  // namespace slidelink::spectral
