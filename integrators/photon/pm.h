// pm: Jensen's two-pass photon mapping (Jensen 1996; "Realistic Image
// Synthesis Using Photon Mapping", 2001), a configuration of the family's
// one photon mapper (integrators/photon/photon_mapper.h). Every pass traces
// a new global map (all non-delta hits) and, when the scene has mirrors or
// glass, a caustic map (L S+ D paths), builds k-d trees over them, then takes
// one camera sample per pixel: specular chains from the eye are followed
// exactly; at the first diffuse vertex, direct light by light sampling (MIS
// with the cosine sample), caustics from the caustic map (k nearest), and
// indirect light by final gathering (one cosine bounce, the global map's
// estimate where it lands) or, with gather=false, from the global map
// directly (its direct and caustic photons left out). Passes are
// independent, so their average keeps the bias of one map of `photons` and
// loses variance as 1 / passes (the tests' standard errors rely on this).
// Parameters and defaults: photonMapperParams() (`testbed --list`).
// --max-bounces N: a photon stored after k events is used only where the
// camera path has at most N - k - 1 events before it; whole paths have at most N.
#pragma once

#include <memory>

#include "core/render/integrator.h"
#include "core/render/params.h"

namespace tb {

std::vector<ParamSpec> photonMapperParams();
std::unique_ptr<Integrator> makePhotonMapper(const ParamMap& params);

}  // namespace tb
