// vpm: volumetric photon mapping (Jensen and Christensen 1998, "Efficient
// simulation of light transport in scenes with participating media using
// photon maps"; Jensen 2001, ch. 10), a configuration of the family's one
// photon mapper (integrators/photon/photon_mapper.h). Every pass traces
//   - a surface map, photons at non-delta surfaces, direct ones marked
//     (light sampling does those);
//   - a volume map (scenes with media only) of the medium collisions after
//     the first event (single scattering is done by light sampling),
// then one camera sample per pixel. The camera ray follows specular chains
// exactly; along each segment, in a medium:
//   estimator=collision: delta tracking picks a collision x with density
//     T sigma_t; the sample ends there with weight albedo and
//       single(x)  light sampling, HG phase, ratio-tracked transmittance,
//       multi(x)   (1 / sigma_t(x)) sum_p p(w, -w_p) dPhi_p / (4/3 pi r^3)
//     over the k-nearest ball of the volume map
//     (integrators/photon/density.h);
//   estimator=march: Jensen's ray marching with a jittered step:
//     L += T albedo (sigma_t single + sum p dPhi / V) step, T *= exp(-sigma_t step);
//   estimator=beam: the beam radiance estimate (Jarosz, Zwicker and Jensen
//     2008) for multiple scattering over the whole segment,
//       L += sum_p albedo T(t_p) p(w, -w_p) dPhi_p K(d_p)
//     over the volume photons within r of the ray (K: the ball kernel
//     integrated along the ray, density.h; T by ratio tracking), then delta
//     tracking as for collision, with single scattering alone at the collision.
// radius=shrinking (Knaus and Zwicker 2011): per pass the surface r^2, the
// volume r^3 (collision, march) and the beam's r^2 (its kernel is 2-D across
// the ray) shrink by (i + alpha) / (i + 1), so bias and variance both vanish.
// At the first diffuse surface: direct light by light sampling with MIS
// against one cosine sample (both with transmittance), and the indirect rest
// from the surface map read directly (direct photons left out), k nearest.
// Parameters and defaults: volumetricPhotonMapperParams() (`testbed --list`).
// --max-bounces N: a photon stored after k events is used only where the
// camera path has at most N - k - 1 events before it.
#pragma once

#include <memory>

#include "core/render/integrator.h"
#include "core/render/params.h"

namespace tb {

std::vector<ParamSpec> volumetricPhotonMapperParams();
std::unique_ptr<Integrator> makeVolumetricPhotonMapper(const ParamMap& params);

}  // namespace tb
