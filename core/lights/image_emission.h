// Where light subpaths and photons start: the image-driven luminaire choice
// (`light_paths=image`) of bdpt and lt. A short first pass of camera paths
// estimates each luminaire's contribution to the image,
//   C_l = sum over the pass of beta f |cos theta_i| cos theta_L Le / (d^2 pdfA)
// for the light points that next-event estimation through `nee` chooses and
// finds unoccluded, and core/lights/emission.h turns C into a pmf with a
// power floor. The estimate only shapes a distribution (every luminaire
// keeps probability >= floor x its power share), so it is accumulated in
// double and needs no MIS. Deterministic: path k draws from
// Rng(seed, 0x1ED5, k).
#pragma once

#include <memory>

#include "core/lights/emission.h"
#include "core/lights/light_sampler.h"
#include "core/render/integrator.h"
#include "core/render/params.h"

namespace tb {

// By image from `paths` camera paths; one-light scenes get power (nothing to choose).
std::unique_ptr<EmissionDistribution> imageDrivenEmission(const RenderContext& ctx, const LightSampler& nee, int paths,
                                                          float powerFloor);

// The `light_paths` parameter (one spec for every integrator that has it) and its value.
ParamSpec lightPathsParam();
EmissionKind lightPathsFrom(const ParamMap& params);

}  // namespace tb
