// pt: unidirectional path tracing (Kajiya 1986) with next-event estimation,
// BSDF and light samples combined by the power heuristic (Veach 1997, sec.
// 9.2.4); next-event estimation is core/lights/direct_light.h, the luminaire
// choice core/lights/light_sampler.h. Optional Russian roulette on the path
// throughput.
// Media ('v' lines, core/scene/medium.h): free flights by delta tracking
// (Woodcock et al. 1965), a medium collision scatters by Henyey-Greenstein
// with weight albedo, next-event estimation multiplies by the ratio-tracked
// transmittance (Novak et al. 2014). Medium events count as bounces.
// Parameters and defaults: pathTracerParams() (`testbed --list`).
// Bounce counting: directly seen emission is bounce 0; --max-bounces N keeps
// paths with at most N scattering events.
#pragma once

#include <memory>

#include "core/render/integrator.h"
#include "core/render/params.h"

namespace tb {

std::vector<ParamSpec> pathTracerParams();
std::unique_ptr<Integrator> makePathTracer(const ParamMap& params);
// pt without the emission seen at the first hit (in media: after no collision), for a method
// that estimates that term apart (pssmlt: integrators/mcmc/pssmlt.h).
std::unique_ptr<Integrator> makePathTracerWithoutDirectEmission(const ParamMap& params);

}  // namespace tb
