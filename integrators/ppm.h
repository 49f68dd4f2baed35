// ppm: probabilistic progressive photon mapping (Knaus and Zwicker 2011).
// Pass i traces `photons_per_pass` new photons, rebuilds the FLANN tree and
// estimates, at the first diffuse vertex of each camera path (specular chains
// from the eye followed exactly), the reflected radiance with the fixed radius
// r_i, where r_{i+1}^2 = r_i^2 (i + alpha) / (i + 1) (their eq. 16). The image
// is the average of the passes: variance falls as N^-alpha and bias as
// N^(alpha - 1), so the error goes to zero (for alpha = 2/3 both give RMSE ~
// N^-1/3) and --time runs keep improving.
//
// Parameters (--param key=value):
//   photons_per_pass=50000
//   alpha=0.6667            in (0, 1)
//   initial_radius=0        r_1 in m; 0 = 0.02 x the smallest extent of the scene's
//                           bounding box (0.06 m in the seed rooms)
//   kernel=epanechnikov     box, cone or epanechnikov
//   visualize=none          photons: also write NAME.photons.exr (flux density at the first diffuse hit)
//   index=flann             flann or nanoflann
// --max-bounces as in pm: photon events + camera events <= N.
#pragma once

#include <memory>

#include "../core/integrator.h"
#include "../core/params.h"

namespace tb {

std::vector<ParamSpec> progressivePhotonMapperParams();
std::unique_ptr<Integrator> makeProgressivePhotonMapper(const ParamMap& params);

}  // namespace tb
