// vcm: vertex connection and merging (Georgiev, Krivanek, Davidovic and
// Slusallek 2012; the same estimator as Hachisuka, Pantaleoni and Jensen's
// unified path sampling, 2012), and bpm, bidirectional photon mapping (its
// merging half; Vorba 2011).
//
// Pass i traces one light subpath per pixel (light_subpaths = m: m of them,
// K = m N; m > 1 is measured in results/merge_weights) (bdpt's light subpaths, their
// luminaires chosen as bdpt's: light_paths=image by an estimate of each
// one's contribution to the image from a short camera pass in pass 0, with a
// power floor, light_paths.h), keeps its vertices, and builds a range search
// over the non-delta ones after the luminaire (a hashed grid or FLANN's k-d
// tree, integrators/photon's maps). The camera subpath of pixel p then, at
// each of its vertices,
//   - connects to light subpath p (and, with m > 1, splats subpaths
//     p + j N, j < m, to the camera: t = 1, s >= 2, counted m times by the
//     MIS, each splat 1 / m of its value): every bdpt strategy (s, t), the camera
//     reaching a luminaire (s = 0) and light vertices splatted to the camera
//     (t = 1) included; s = 1 (t >= 2) with a fresh luminaire point chosen by
//     the light sampler at the camera vertex (light_sampler, spatial by
//     default, as bdpt's), wherever that choice differs from the light
//     subpath's (several luminaires, not both by power);
//   - merges with every stored light vertex of any subpath within r_i:
//     beta_C f beta_L / (K pi r_i^2), K light paths per pass (a box kernel);
//     by default (merge=first) only at its first non-delta vertex, the
//     visible point as photon mapping gathers (behind mirrors and glass),
//     with merge=all at every non-delta vertex;
// In participating media (the subpaths' medium vertices, subpath.h) the
// connections are bdpt's, and a camera medium vertex merges with the light
// subpaths' medium vertices within r_v in 3-D (Krivanek et al. 2014's
// point-point estimator): beta_C / sigma_s(x) p beta_L / (N (4/3) pi r_v^3),
// p the phase function, sigma_s divided out once (both betas carry it), with
// r_v,i = r_1 i^((alpha - 1) / 3) so that its kernel volume shrinks as the
// disc's area does; surface vertices merge only with surface ones.
// and all of them are combined by one MIS over connections and merges
// (vcm_mis.h, O(1) per vertex; vertex 0 with two densities there, the light
// sampler's for s = 1 and the emission's for the rest). The radius shrinks per pass,
//   r_i = r_1 i^((alpha - 1) / 2),   i = 1, 2, ...
// (Georgiev et al., sec. 5), so the merges' bias vanishes and vcm is
// consistent; the connections alone are unbiased.
// Modes: vcm (default); vc (`mode=vc`): merging off, the connections alone
// under the same MIS in vcm's own code (its light pass; the estimator of a
// block that does not merge), with directly seen emission weighted as vcm weighs it
// (emission=footprint by default, as bdpt) and variance-aware MIS
// (vmis=true by default), and the merging keys (alpha, initial_radius,
// index, merge) are not read; and `bpm`: merging, the camera reaching a
// luminaire (s = 0) and, with nee=true (default), next-event estimation:
// strategy s = 1 at every camera vertex t >= 2, a luminaire point chosen by
// light_sampler (spatial) as vcm's and bdpt's, so that bpm's direct light is
// sampled as every other method's is (ppm's included); no other connections,
// no footprint or variance-aware weights (its own keys are mis, nee,
// light_sampler, light_paths and the merging ones; with nee=false no
// strategy samples a luminaire point from a surface, and its
// light_paths=image estimate uses the light tree, as lt's).
// Where vcm merges (merge_choice; merge_choice.h): by default (moments) per
// 16 x 16 block, from moments measured in passes 8-15 (every block's merges
// computed beside vc's estimate, which is what those passes add to the
// image, their merges at a late pass's radius): a block merges iff its
// relative variance times a counted cost beats the connections' alone, and
// the blocks merge only if the whole image gains, vcm's own code's cost
// counted, and so it does on passes the choice was not made from (two
// folds of the measured passes; results/atlas: on every seed scene and in
// the clouds no block merges at 96 x 72; with scene5's sphere filling the
// view some blocks do, tests/integrator_test.cpp); always merges
// everywhere, checker in a fixed pattern (for tests). A pass where no pixel merges (passes 0-7, and every later one when
// no block does) is bdpt's estimator with vcm's parts (eta = 0 in every
// weight), and bdpt's code renders it (bdpt.h: a light subpath per sample,
// no light pass, no map, its luminaire choice shared), so that where merges
// do not pay vcm costs what bdpt costs; strategy images (strategies=true)
// keep vcm's own code in every pass. A path's weights take eta
// from the pixel its film point lies in: the camera pixel for t >= 2
// connections and merges, the landing pixel for t = 1 splats; where that
// pixel does not merge, eta = 0 in every weight of the path, so each pixel is
// vcm's or vc's estimator and each path's weights still sum to one. Both
// weight routes take that eta (the recursion through the subpath sums D, the
// explicit one used with vmis directly). The camera sums are per pixel; the
// light subpaths' are shared by all pixels, and with merge=first they carry
// no eta (a light vertex merges only as the eye's first hit, the t = 1 term
// the connection weight adds with the landing pixel's eta), so one array
// serves both; with merge=all a second one with eta = 0 is kept. When no
// block merges, no map is built and no range query made.
// camis=true (vcm and bpm; off by default): correlation-aware merges
// (Grittmann, Georgiev and Slusallek 2021; vcm_mis.h's correlationRatios),
// every weight in the explicit form; measured against the choice above in
// results/merge_weights.
// Parameters and defaults: vcmParams(), bpmParams() (`testbed --list`).
// --max-bounces N: connections and merges form paths of at most N events.
#pragma once

#include <memory>

#include "core/render/integrator.h"
#include "core/render/params.h"

namespace tb {

std::vector<ParamSpec> vcmParams();
std::unique_ptr<Integrator> makeVcm(const ParamMap& params);
std::vector<ParamSpec> bpmParams();
std::unique_ptr<Integrator> makeBpm(const ParamMap& params);

}  // namespace tb
