// Metropolis-Hastings over primary sample space, shared by pssmlt and mmlt
// (Veach and Guibas 1997; Kelemen et al. 2002; pbrt-v3's MLTIntegrator).
//
// Target: a chain visits primary-sample vectors x in proportion to I(x), the
// path's scalar contribution (one float channel: I = f). Proposal y: a large
// step with probability pLarge, else a small step (primary_samples.h); both
// are symmetric, so the acceptance is a = min(1, I(y) / I(x)).
//
// Estimate: expected-value splatting (Veach 1997, sec. 11.5; pbrt-v3's
// MLTIntegrator): every iteration adds (1 - a) f(x) / I(x) to the pixel of
// x and a f(y) / I(y) to that of y, and a pixel's value is b times its splats
// over the iterations. b = E[I] over the unit cube, from a bootstrap of
// independent vectors whose film positions are stratified by pixel (every
// pixel `bootstrap` times per group), pooled with every large step so far
// (uniform vectors too): b stays outside the splats, so the image is rescaled
// as b improves, and b's error, which no number of small steps reduces,
// falls with the render (measured: with b fixed after the bootstrap the
// chains' test error held still from 1280 to 5120 passes).
// Each chain starts from a bootstrap vector resampled in proportion to its I
// (no start-up bias from one seed path).
//
// Units of work: `chains` chains in `groups` independent groups. A group has
// its own share of the bootstrap, its b and its chains, so each group is a
// whole MLT estimate of the image and their spread is the image's standard
// error (a chain's passes are correlated: per-pass errors would understate it).
// Methods with several depths (mmlt: path lengths) target each depth's I_d
// with its own chains and b_d. Every pass moves each chain m = round(mutations
// x pixels / chains) steps; chains run in parallel, their splats merged in
// chain order, so images are bit-identical for any thread count. After each
// pass a pixel is (1 / groups) sum over groups and depths of
// b_gd x pixels / (iterations of the gd chains) x splats_gd (finishPass sets it).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "core/render/integrator.h"
#include "core/render/params.h"
#include "core/scene/medium.h"
#include "integrators/mcmc/primary_samples.h"

namespace tb {

struct MetropolisParams {
    float largeStep = 0.6f;    // pLarge
    int chains = 1024;
    int64_t bootstrap = 1;  // vectors per pixel per group (each evaluated at every depth the method has)
    float mutations = 4;        // per pixel per pass, over all chains
    float smallStep = 1.0f / 16;  // s2 (s1 = s2 / 16)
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
// The two splat weights above, (1 - a) / I(x) and a / I(y); multiply f(x) and f(y), then b.
struct SplatWeights {
    float current = 0, proposal = 0;
};
SplatWeights splatWeights(float Ix, float Iy, float a);

// One iteration of a chain whose current path is `current`: proposes with
// `x`, evaluates through `path(x)`, splats both weighted paths through
// `splat(PathSample, weight)`, accepts or rejects.
struct StepResult {
    bool accepted = false, large = false;
    float proposalI = 0;  // a large step's I: an independent uniform sample for b
};
template <class PathFn, class SplatFn>
StepResult metropolisStep(PrimarySamples& x, PathSample& current, float pLarge, PathFn&& path, SplatFn&& splat) {
    StepResult r;
    r.large = x.uniform() < pLarge;
    x.startIteration(r.large);
    const PathSample proposal = path(x);
    r.proposalI = proposal.f;
    const float a = acceptance(current.f, proposal.f);
    const SplatWeights w = splatWeights(current.f, proposal.f, a);
    if (w.current > 0) splat(current, w.current);
    if (w.proposal > 0) splat(proposal, w.proposal);
    if (x.uniform() < a) {
        x.accept();
        current = proposal;
        r.accepted = true;
        return r;
    }
    x.reject();
    return r;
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
    void finishPass(Film& film, int64_t passesDone) const final;
    void reportStats(IntegratorStats& st) const final;
    uint64_t memoryEstimate(const RenderContext& ctx) const override;
    Counters ownCounters() const final { return counters_; }

protected:
    virtual void prepareMethod(const RenderContext&) {}
    virtual void beginMethodPass(const RenderContext&, int /*pass*/) {}
    virtual void reportMethodStats(IntegratorStats&) const {}
    virtual int depthCount(const RenderContext&) const { return 1; }
    virtual PathSample path(const RenderContext& ctx, PrimarySamples& x, int depth) const = 0;
    // A method whose paths leave out the emission seen at the first hit
    // (pssmlt on surfaces, mmlt's two-vertex paths) says so after
    // prepareMethod: the driver's per-pixel calls estimate that term with one
    // camera ray per pixel per pass (from the run's sampler: --sampler),
    // pass k counting for group k mod groups, and the image adds it. A few
    // pixels seeing a small bright luminaire would otherwise hold most of b's
    // variance, and through b every pixel's (Mitsuba's PSSMLT renders direct
    // light apart for the same reason, its `directSamples`).
    virtual bool directEmissionApart() const { return false; }
    // In media the emission seen directly is attenuated: times a ratio-tracked
    // transmittance to the first surface (one unbiased estimate per ray).
    MajorantMode directMajorant_ = MajorantMode::Grid;
    const MetropolisParams& metropolis() const { return params_; }

private:
    struct Chain {
        PrimarySamples x;
        PathSample current;
        int depth = 0, group = 0;
        bool live = false;
    };
    void bootstrap(const RenderContext& ctx);
    PrimarySamples freshSamples(const RenderContext& ctx, uint64_t stream) const;
    void startBootstrap(PrimarySamples& x, int64_t i) const;

    MetropolisParams params_;
    int depths_ = 1, width_ = 0, height_ = 0;
    uint64_t seed_ = 1;
    int64_t perChainPerPass_ = 1, perGroupBootstrap_ = 0;
    double bBootstrap_ = 0, bootstrapSeconds_ = 0;
    // per (group, depth): the bootstrap's mean; the large steps' sum and count
    std::vector<double> bootMean_, lSum_, lCount_;
    std::vector<int64_t> iterationsAt_;            // per (group, depth): iterations of its chains
    std::vector<std::vector<double>> splats_;      // per (group, depth): splats per pixel, all passes
    std::vector<Chain> chains_;
    bool directApart_ = false;
    int currentPass_ = 0;
    mutable std::vector<std::vector<double>> directSum_;  // per group: the first hit's emission, per pixel
    std::vector<int64_t> directPasses_;                   // per group
    int64_t passes_ = 0, iterations_ = 0, accepted_ = 0, largeSteps_ = 0, largeAccepted_ = 0, startMismatches_ = 0;
    int64_t zeroGroups_ = 0;
    double bOf(size_t gd) const;
    double groupB(int g) const;
    size_t bootstrapPixel(int64_t i) const;
    Counters counters_;
};

}  // namespace tb
