// bdpt: bidirectional path tracing (Veach and Guibas 1995; Veach 1997, ch. 10)
// with every strategy (s, t): s = 0 (the camera path reaches a luminaire),
// t = 1 (light vertices seen by the camera, splatted), and the connections in
// between, combined by multiple importance sampling over all valid
// strategies of each path (balance or power heuristic). Two refinements of
// the weights, each measured (results/bdpt_emission/README.md):
//   - directly seen emission, the two strategies of a two-vertex path, by
//     their variance given each pixel's luminaire footprint
//     (integrators/bidirectional/emission_mis.h);
//   - paths of three or more vertices, the camera strategies' densities
//     scaled by their measured second moments
//     (integrators/bidirectional/variance_mis.h).
// The s = 1 strategy samples a fresh light point at the camera vertex with
// the light sampler (core/lights/light_sampler.h); light subpaths start from
// luminaires chosen by power or by their estimated contribution to the image
// (core/lights/image_emission.h). One-light scenes skip both
// choices. Strategy images (Veach's fig. 10.3) are extra layers
// NAME.s1_t2_w.exr (weighted) and NAME.s1_t2_u.exr (unweighted).
// In participating media the subpaths have medium vertices and every
// connection a ratio-tracked transmittance (integrators/bidirectional/subpath.h).
// Parameters and defaults: bdptParams() (`testbed --list`).
// --max-bounces N: paths of at most N scattering events.
#pragma once

#include <memory>

#include "core/render/integrator.h"
#include "core/render/params.h"

namespace tb {

std::vector<ParamSpec> bdptParams();
std::unique_ptr<Integrator> makeBdpt(const ParamMap& params);

// bdpt's estimator one strategy at a time, for multiplexed MLT
// (integrators/mcmc/mmlt.h): a camera subpath of t vertices through raster
// point (cx, cy) and a light subpath of s vertices, drawn from `sampler` at
// bdpt's dimensions, connected; `value` is the path's contribution times its
// MIS weight among the s + t strategies of its length, and (x, y) the raster
// point it adds to (t = 1: where the light vertex is seen). The weights are
// bdpt's; vmis (measured per pixel from bdpt's own samples) is off.
struct StrategySample {
    float value = 0, x = 0, y = 0;
};
class EmissionDistribution;
class LightSampler;
class BdptStrategies : public Integrator {
public:
    virtual StrategySample strategy(const RenderContext& ctx, Sampler& sampler, float cx, float cy, int s, int t) const = 0;
    // The light subpaths' luminaire choice (by power, or with light_paths=image
    // the estimate made in pass 0) and the light sampler of s = 1 (built in
    // prepare, its spatial cells on first use): vcm's passes share its bdpt's.
    virtual const EmissionDistribution& lightPaths() const = 0;
    virtual const LightSampler& lightSampler() const = 0;
};
std::unique_ptr<BdptStrategies> makeBdptStrategies(const ParamMap& params);

}  // namespace tb
