// ppm: probabilistic progressive photon mapping (Knaus and Zwicker 2011), a
// configuration of the family's one photon mapper
// (integrators/photon/photon_mapper.h). Pass i traces new photons, rebuilds
// the tree and estimates, at the first diffuse vertex of each camera path
// (specular chains from the eye followed exactly), the reflected radiance
// with the fixed radius r_i, where r_{i+1}^2 = r_i^2 (i + alpha) / (i + 1)
// (their eq. 16). The image is the average of the passes: variance falls as
// N^-alpha and bias as N^(alpha - 1), so the error goes to zero (for
// alpha = 2/3 both give RMSE ~ N^-1/3) and --time runs keep improving.
// nee=true is stochastic PPM as pbrt implements it (Hachisuka and Jensen
// 2009): the visible point's direct light by light sampling and a cosine
// sample under MIS, the photons only for the rest (the rule: ppm.cpp).
// radius=pixel replaces the one schedule by each pixel's radius from the
// photons its visible points found (Hachisuka and Jensen's N, r update;
// integrators/photon/photon_mapper.h).
// Parameters and defaults: progressivePhotonMapperParams() (`testbed --list`).
// --max-bounces as in pm: photon events + camera events <= N.
#pragma once

#include <memory>

#include "core/render/integrator.h"
#include "core/render/params.h"

namespace tb {

std::vector<ParamSpec> progressivePhotonMapperParams();
std::unique_ptr<Integrator> makeProgressivePhotonMapper(const ParamMap& params);

}  // namespace tb
