// lt: light tracing (Arvo and Kirk 1990), BDPT's t = 1 strategies alone
// (Veach 1997, sec. 10.2): one light path per camera sample, each non-delta
// vertex connected to the eye and splatted. Camera-seen specular chains
// (a luminaire seen in a mirror, L S+ E) are reachable only with a camera
// ray for directly seen emission (emission != light), weighted against the
// (1, 1) splat as in integrators/bidirectional/emission_mis.h.
// In media: medium vertices on the light path, each connected to the eye
// through a ratio-tracked transmittance (integrators/bidirectional/subpath.h).
// Parameters and defaults: lightTracerParams() (`testbed --list`).
// --max-bounces N as for pt.
#pragma once

#include <memory>

#include "core/render/integrator.h"
#include "core/render/params.h"

namespace tb {

std::vector<ParamSpec> lightTracerParams();
std::unique_ptr<Integrator> makeLightTracer(const ParamMap& params);

}  // namespace tb
