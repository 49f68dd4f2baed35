// pm: Jensen's two-pass photon mapping (Jensen 1996; "Realistic Image
// Synthesis Using Photon Mapping", 2001). Every pass traces a new global map
// (all non-delta hits) and, when the scene has mirrors or glass, a caustic map
// (L S+ D paths), builds FLANN k-d trees over them, then takes one camera
// sample per pixel: specular chains from the eye are followed exactly; at the
// first diffuse vertex, direct light by light sampling (MIS with the cosine sample, as pt), caustics from the
// caustic map, and indirect light by final gathering (one cosine bounce, the
// global map's estimate where it lands) or, with gather=false, from the global
// map directly (its direct and caustic photons left out). Passes are
// independent, so their average keeps the bias of one map of `photons` and
// loses variance as 1 / passes (the tests' standard errors rely on this).
//
// Parameters (--param key=value), defaults chosen for scene4 / scene7 (6 x 3 x 6 m rooms):
//   photons=50000           photons emitted per pass for the global map
//   caustic_photons=50000   photons emitted per pass for the caustic map (specular scenes only)
//   k=50                    nearest photons per estimate
//   max_radius=0            search radius cap in m; 0 = 0.1 x the smallest extent of the
//                           scene's bounding box (0.3 m in the seed rooms)
//   kernel=epanechnikov     box, cone or epanechnikov (core/photon_estimate.h)
//   gather=true             final gathering (false: read the global map at the first diffuse hit)
//   visualize=none          photons: also write NAME.photons.exr, the global map's flux density
//                           (W/m^2) at the first diffuse hit
//   index=flann             flann or nanoflann (comparison)
// --max-bounces N: a photon stored after k events is used only where the camera
// path has at most N - k - 1 events before it; whole paths have at most N.
#pragma once

#include <memory>

#include "../core/integrator.h"
#include "../core/params.h"

namespace tb {

std::vector<ParamSpec> photonMapperParams();
std::unique_ptr<Integrator> makePhotonMapper(const ParamMap& params);

}  // namespace tb
