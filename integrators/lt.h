// lt: light tracing, BDPT's t = 1 strategies alone (Veach 1997, sec. 10.2):
// one light path per camera sample, each non-delta vertex connected to the
// eye and splatted. Camera-seen specular chains (e.g. a luminaire seen in a
// mirror) are not reachable by this estimator and stay black.
//
// Parameters: emission=image (luminaires chosen by their estimated contribution
// to the image, see core/light_emission.h; one-light scenes skip it) or power.
// --max-bounces N as for pt.
#pragma once

#include <memory>

#include "../core/integrator.h"
#include "../core/params.h"

namespace tb {

std::vector<ParamSpec> lightTracerParams();
std::unique_ptr<Integrator> makeLightTracer(const ParamMap& params);

}  // namespace tb
