// bdpt: bidirectional path tracing (Veach 1997, ch. 10) with every strategy
// (s, t): s = 0 (the camera path reaches a luminaire), t = 1 (light vertices
// seen by the camera, splatted), and the connections in between, combined by
// multiple importance sampling over all valid strategies of each path.
//
// Parameters (--param key=value):
//   mis=balance          balance or power (beta = 2) heuristic. Balance is the
//                        default by measurement (results/bdpt_emission/report.md:
//                        at equal spp on the same paths it is 12% lower in MSE on
//                        scene1 and scene2, 4% on scene8, within 1% elsewhere,
//                        scene4 and scene7 included).
//   strategies=false     also write one image per strategy (s, t), weighted and
//                        unweighted (NAME.s1_t2_w.exr, NAME.s1_t2_u.exr), as in
//                        Veach's fig. 10.3
//   strategies_max=5     longest path (vertices s + t) given its own images
//   light_sampler=tree   luminaire choice of the s = 1 strategy (tree, power,
//                        uniform): with anything but the light subpaths' own
//                        choice, s = 1 samples a fresh light point at the
//                        camera vertex, and MIS uses that density for it
//   light_paths=image    luminaire choice of light subpaths: image (each
//                        light's estimated contribution to the image from a
//                        short first pass; see core/light_emission.h) or power.
//                        One-light scenes skip both choices (bit-identical).
//   emission=footprint   directly seen emission, the two strategies of a
//                        two-vertex path (core/emission_mis.h): veach (misWeight
//                        over both), camera ((0, 2) alone, pbrt), light ((1, 1)
//                        alone) or footprint (inverse-variance weights from each
//                        pixel's coverage by luminaires; the default by
//                        measurement, same report).
// --max-bounces N has the pt meaning: paths of at most N scattering events.
#pragma once

#include <memory>

#include "../core/integrator.h"
#include "../core/params.h"

namespace tb {

std::vector<ParamSpec> bdptParams();
std::unique_ptr<Integrator> makeBdpt(const ParamMap& params);

}  // namespace tb
