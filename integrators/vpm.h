// vpm: volumetric photon mapping (Jensen and Christensen 1998, "Efficient
// simulation of light transport in scenes with participating media using
// photon maps"; Jensen 2001, ch. 10). Every pass traces
//   - a surface map (core/volume_photon_tracer.h, `photons` emitted), photons
//     at non-delta surfaces, direct ones flagged (light sampling does those);
//   - a volume map (`volume_photons` emitted; scenes with media only) of the
//     medium collisions after the first event (single scattering is done by
//     light sampling),
// both FLANN k-d trees (core/photon_map.h), then one camera sample per pixel.
// The camera ray follows specular chains exactly; along each segment, in a medium:
//   estimator=collision (default): delta tracking picks a collision x with
//     density T sigma_t; the sample ends there with weight albedo and
//       single(x)  light sampling, HG phase, ratio-tracked transmittance,
//       multi(x)   (1 / sigma_t(x)) sum_p p(w, -w_p) dPhi_p / (4/3 pi r^3)
//     over the k - 1 nearest volume photons inside the k-th's sphere (radius
//     capped by max_radius; fewer than k: the whole max_radius sphere).
//   estimator=march: Jensen's ray marching with a jittered step `step` (m):
//     L += T albedo (sigma_t single + sum p dPhi / V) step, T *= exp(-sigma_t step).
// At the first diffuse surface: direct light by light sampling with MIS against
// one cosine sample (both with transmittance), and the indirect rest from the
// surface map read directly (direct photons left out), k nearest, as pm with
// gather=false. A photon stored after k events is used only where the camera
// path has at most N - k - 1 events before it (--max-bounces N).
//
// Parameters (--param key=value):
//   photons=50000         photons emitted per pass for the surface map
//   volume_photons=50000  photons emitted per pass for the volume map
//   k=50                  nearest photons per estimate (surface and volume)
//   max_radius=0          search radius cap in m; 0 = 0.1 x the smallest extent of the scene's bounds
//   estimator=collision   collision or march
//   step=0.05             ray-marching step in m (estimator=march)
//   majorant=grid         grid or global (delta and ratio tracking)
#pragma once

#include <memory>

#include "../core/integrator.h"
#include "../core/params.h"

namespace tb {

std::vector<ParamSpec> volumetricPhotonMapperParams();
std::unique_ptr<Integrator> makeVolumetricPhotonMapper(const ParamMap& params);

}  // namespace tb
