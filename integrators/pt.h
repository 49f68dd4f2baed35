// pt: unidirectional path tracing with next-event estimation, BSDF and light
// samples combined by the power heuristic (Veach 1997, sec. 9.2.4).
//
// Parameters (--param key=value):
//   nee=true       next-event estimation; false = BSDF sampling only
//   rr=false       Russian roulette on the path throughput
//   rr_depth=3     first bounce at which roulette may end a path
//   light_sampler=tree  which luminaire next-event estimation samples: tree
//                  (light BVH: power, distance, orientation), power, uniform;
//                  one-light scenes always sample their one light
//   majorant=grid  media: delta/ratio tracking against the majorant grid, or
//                  global (one majorant per box), for comparison
// Media ('v' lines, core/medium.h): free flights by delta tracking, a medium
// collision scatters by Henyey-Greenstein with weight albedo, next-event
// estimation multiplies by the ratio-tracked transmittance. Medium events
// count as bounces.
// Bounce counting: directly seen emission is bounce 0; --max-bounces N keeps
// paths with at most N scattering events.
#pragma once

#include <memory>

#include "../core/integrator.h"
#include "../core/params.h"

namespace tb {

std::vector<ParamSpec> pathTracerParams();
std::unique_ptr<Integrator> makePathTracer(const ParamMap& params);

}  // namespace tb
