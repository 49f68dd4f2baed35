// ptmis: path tracing with Veach's three estimators of direct light at every
// non-delta vertex (Veach 1997, ch. 9, fig. 9.2, applied at every bounce):
//   strategy=light  next-event estimation only; emission that a scattered
//                   ray finds counts only after a delta vertex (or as seen)
//   strategy=bsdf   the scattered ray only (no light samples)
//   strategy=mis    both, weighted by the balance or power heuristic
// Each is unbiased, so all three converge to pt's image; they differ in
// variance: light sampling wins on small luminaires, BSDF sampling on large
// ones seen at grazing angles, MIS is never much worse than the better one.
// The worked example of integrators/README.md, written as a reader's first
// integrator: no media, no Russian roulette, every material through
// bsdfSample / bsdfEval.
// Parameters and defaults: ptmisParams() (`testbed --list`).
#pragma once

#include <memory>

#include "core/render/integrator.h"
#include "core/render/params.h"

namespace tb {

std::vector<ParamSpec> ptmisParams();
std::unique_ptr<Integrator> makePtmis(const ParamMap& params);

}  // namespace tb
