// ppm: probabilistic progressive photon mapping (Knaus and Zwicker 2011), a
// configuration of the family's one photon mapper
// (integrators/photon/photon_mapper.h). Pass i traces new photons, builds
// their range search (a hashed grid or a k-d tree) and estimates, at the
// first diffuse vertex of each camera path (specular chains from the eye
// followed exactly), the reflected radiance
// with the fixed radius r_i, where r_{i+1}^2 = r_i^2 (i + alpha) / (i + 1)
// (their eq. 16). The image is the average of the passes: variance falls as
// N^-alpha and bias as N^(alpha - 1), so the error goes to zero (for
// alpha = 2/3 both give RMSE ~ N^-1/3) and --time runs keep improving.
// What the photons estimate (`estimate`; the rules: ppm.cpp):
//   photons  all of the visible point's reflected light (the teaching form);
//   nee      stochastic PPM as pbrt implements it (Hachisuka and Jensen
//            2009): direct light by light sampling and a cosine sample under
//            MIS, the photons only for the rest;
//   gather   nee, then the cosine sample reads the global map where it lands
//            (final gathering, Jensen 2001 ch. 9, with the shrinking radius)
//            and a caustic map gives the L S+ D light at the visible point.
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
