// Where light subpaths and photons start: the image-driven luminaire choice
// (`light_paths=image`) of bdpt, lt, vcm, bpm and the photon mappers (pm, ppm, vpm). A
// short first pass of camera paths estimates each luminaire's contribution to
// the image,
//   C_l = sum over the pass of beta f |cos theta_i| cos theta_L Le / (d^2 pdfA)
// for the light points that next-event estimation through `nee` chooses and
// finds unoccluded, at every vertex of paths of up to --max-bounces events,
// and core/lights/emission.h turns C into a pmf with a power floor. The
// estimate only shapes a distribution (every luminaire keeps probability >=
// floor x its power share, and the particle's weight divides by that pmf), so
// it is accumulated in double and needs no MIS. Deterministic: path k draws
// from Rng(seed, 0x1ED5, k). (Peter and Pietrek 1998, importance-driven
// photon emission, reduced to one number per luminaire.)
//
// What C_l measures, for photons: luminaire l's share of the image's light-
// sampled radiance; a luminaire in an unseen room that lights a seen room
// through a doorway counts, through the camera paths that reach its room or
// see it from the doorway. The photon mappers with light sampling at the
// visible point count only the light sampled beyond it (ImageTarget::
// IndirectLight), which is what their photons carry: counting direct light
// too under-weighs a luminaire that lights the view only through a doorway
// against the view's own (ppm on scenes 9 and 10: 1.1-1.2x in relMSE at
// equal time, one rough measurement); ppm with estimate=photons counts all.
// What it misses: (1) light that reaches the view only through mirrors or
// glass (no light sampling there: such a luminaire gets its floor); (2)
// luminaires the pass never reaches (their floor); (3) that a photon's
// value is its variance reduction, not its share of the mean. None of these
// biases the image, they only cost variance.
// Only luminaires are chosen: the point stays uniform and the direction
// cosine-distributed, so a luminaire whose reach the camera sees only in part
// still spends photons on the part it does not see. In the seed scenes each
// fixture lights one room that the view covers, or one bounce from the view
// covers, nearly whole, while the luminaire choice is where the factor of 100
// rooms lies. The next step would be directions (or cells of a large
// luminaire) chosen by importance from the same pass: a per-luminaire table
// over (cos theta, phi) of the camera paths' light samples, with the same
// floor, the weight dividing by pdfA pdfW (Peter and Pietrek's importance map;
// Hachisuka and Jensen 2011 adapt photon paths to the visible ones instead).
#pragma once

#include <memory>

#include "core/lights/emission.h"
#include "core/lights/light_sampler.h"
#include "core/render/integrator.h"
#include "core/render/params.h"

namespace tb {

// Which light C_l counts: all that the camera paths' light samples find
// (light subpaths, which carry direct light too), or only the light sampled
// after the first non-delta vertex, the visible point (photon mappers that
// take the visible point's direct light by light sampling: their photons
// carry the rest). The camera paths and their numbers are the same for both.
enum class ImageTarget : uint8_t { AllLight, IndirectLight };

// By image from `paths` camera paths; one-light scenes get power (nothing to choose).
std::unique_ptr<EmissionDistribution> imageDrivenEmission(const RenderContext& ctx, const LightSampler& nee, int paths,
                                                          float powerFloor, ImageTarget target);
// The same with ImageTarget::AllLight (bdpt, lt).
std::unique_ptr<EmissionDistribution> imageDrivenEmission(const RenderContext& ctx, const LightSampler& nee, int paths,
                                                          float powerFloor);

// The `light_paths` parameter (one spec for every integrator that has it) and its value.
ParamSpec lightPathsParam();
EmissionKind lightPathsFrom(const ParamMap& params);

}  // namespace tb
