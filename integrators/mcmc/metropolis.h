// Metropolis-Hastings over primary sample space, shared by pssmlt and mmlt
// (Veach and Guibas 1997; Kelemen et al. 2002; pbrt-v3's MLTIntegrator).
//
// Target: a chain visits primary-sample vectors x in proportion to I(x), the
// path's scalar contribution (one float channel: I = f). Proposal y: a large
// step with probability pLarge, else a small step (primary_samples.h); both
// are symmetric, so the acceptance is a = min(1, I(y) / I(x)).
//
// Estimate (Kelemen et al. 2002, sec. 5): every iteration adds, to the pixels
// of x and y,
//   x: (1 - a) / (I(x) / b + pLarge) f(x)       y: (a + [large]) / (I(y) / b + pLarge) f(y)
// which combines, by the balance heuristic, the chain's states (density I / b,
// one per iteration, as the expected value over accept and reject) with the
// large steps' own uniform samples (density 1, a fraction pLarge of the
// iterations). With pLarge = 0 it is pbrt's b f / I expected-value splatting.
// b = E[I] over the unit cube, estimated by a bootstrap of independent
// uniform vectors; each chain starts from a bootstrap vector resampled in
// proportion to its I (no start-up bias from one seed path).
//
// Units of work: `chains` chains in `groups` independent groups. A group has
// its own share of the bootstrap, its b and its chains, so each group is a
// whole MLT estimate of the image and their spread is the image's standard
// error (a chain's passes are correlated: per-pass errors would understate it).
// Methods with several depths (mmlt: path lengths) target each depth's I_d
// with its own chains and b_d. Every pass moves each chain m = round(mutations
// x pixels / chains) steps; chains run in parallel, their splats merged in
// chain order, so images are bit-identical for any thread count. A chain's
// splats are scaled by pixels / (groups x chains of its depth and group x m),
// and the driver averages the passes.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "core/render/integrator.h"
#include "core/render/params.h"
#include "integrators/mcmc/primary_samples.h"

namespace tb {

struct MetropolisParams {
    float largeStep = 0.3f;    // pLarge
    int chains = 1024;
    int64_t bootstrap = 65536;  // independent vectors (each evaluated at every depth the method has)
    float mutations = 1;        // per pixel per pass, over all chains
    float smallStep = 1.0f / 64;  // s2 (s1 = s2 / 16)
    int groups = 8;
    bool groupImages = false;  // write each group's image as a layer (errors in tests)
};
std::vector<ParamSpec> metropolisParams();
MetropolisParams metropolisFrom(const ParamMap& p);

// One path of a chain: its contribution and the raster point it adds to.
struct PathSample {
    float f = 0, x = 0, y = 0;
};

// Acceptance of a symmetric proposal, min(1, I(y) / I(x)) (I(x) = 0: 1).
float acceptance(float Ix, float Iy);
// The two splat weights above; multiply f(x) and f(y).
struct SplatWeights {
    float current = 0, proposal = 0;
};
SplatWeights splatWeights(float Ix, float Iy, float a, float b, float pLarge, bool largeStep);

// One iteration of a chain whose current path is `current`: proposes with
// `x`, evaluates through `path(x)`, splats both weighted paths through
// `splat(PathSample, weight)`, accepts or rejects. Returns whether it accepted.
template <class PathFn, class SplatFn>
bool metropolisStep(PrimarySamples& x, PathSample& current, float b, float pLarge, PathFn&& path, SplatFn&& splat) {
    const bool large = x.uniform() < pLarge;
    x.startIteration(large);
    const PathSample proposal = path(x);
    const float a = acceptance(current.f, proposal.f);
    const SplatWeights w = splatWeights(current.f, proposal.f, a, b, pLarge, large);
    if (w.current > 0) splat(current, w.current);
    if (w.proposal > 0) splat(proposal, w.proposal);
    if (x.uniform() < a) {
        x.accept();
        current = proposal;
        return true;
    }
    x.reject();
    return false;
}

// The driver of the chains: bootstrap, starts, passes, the image of a pass.
// A method supplies the path of a primary-sample vector at one of its depths
// (pssmlt: one, all path lengths at once; mmlt: each path length).
class MarkovChainIntegrator : public Integrator {
public:
    explicit MarkovChainIntegrator(const MetropolisParams& p) : params_(p) {}
    std::vector<std::string> extraLayers() const override;
    void prepare(const RenderContext& ctx) final;
    void beginPass(const RenderContext& ctx, int pass) final;
    float sample(const RenderContext& ctx, int px, int py, Sampler& sampler, SampleSink& sink) const final;
    void reportStats(IntegratorStats& st) const final;
    uint64_t memoryEstimate(const RenderContext& ctx) const override;
    Counters ownCounters() const final { return counters_; }

protected:
    virtual void prepareMethod(const RenderContext&) {}
    virtual void beginMethodPass(const RenderContext&, int /*pass*/) {}
    virtual void reportMethodStats(IntegratorStats&) const {}
    virtual int depthCount(const RenderContext&) const { return 1; }
    virtual PathSample path(const RenderContext& ctx, PrimarySamples& x, int depth) const = 0;
    const MetropolisParams& metropolis() const { return params_; }

private:
    struct Chain {
        PrimarySamples x;
        PathSample current;
        int depth = 0, group = 0;
        float norm = 0, scale = 0;  // b of the chain's depth in its group; its splats' factor
        bool live = false;
    };
    void bootstrap(const RenderContext& ctx);
    PrimarySamples freshSamples(const RenderContext& ctx, uint64_t stream) const;

    MetropolisParams params_;
    int depths_ = 1, width_ = 0, height_ = 0;
    int64_t perChainPerPass_ = 1, perGroupBootstrap_ = 0;
    std::vector<double> b_;  // per group
    double bMean_ = 0, bStderr_ = 0, bootstrapSeconds_ = 0;
    std::vector<Chain> chains_;
    std::vector<double> passImage_;                // this pass, all groups
    std::vector<std::vector<double>> groupImage_;  // this pass, each group's own estimate
    int64_t passes_ = 0, iterations_ = 0, accepted_ = 0, largeSteps_ = 0, largeAccepted_ = 0, startMismatches_ = 0;
    int64_t zeroGroups_ = 0;
    Counters counters_;
};

}  // namespace tb
