// lt: light tracing, BDPT's t = 1 strategies alone (Veach 1997, sec. 10.2):
// one light path per camera sample, each non-delta vertex connected to the
// eye and splatted. Camera-seen specular chains (e.g. a luminaire seen in a
// mirror) are not reachable by this estimator and stay black.
//
// Parameters:
//   light_paths=image  luminaires chosen by their estimated contribution to the
//                    image (core/light_emission.h; one-light scenes skip it) or power
//   emission=light   directly seen emission (core/emission_mis.h): light (the
//                    splats alone, as above), or one camera ray per sample
//                    weighted against the (1, 1) splat: camera (the ray alone),
//                    veach (power heuristic over the two) or footprint. With a
//                    camera ray, luminaires seen through mirrors and glass
//                    (L S+ E, sampled by no splat) are found too.
// --max-bounces N as for pt.
#pragma once

#include <memory>

#include "../core/integrator.h"
#include "../core/params.h"

namespace tb {

std::vector<ParamSpec> lightTracerParams();
std::unique_ptr<Integrator> makeLightTracer(const ParamMap& params);

}  // namespace tb
