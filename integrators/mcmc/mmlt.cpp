#include "integrators/mcmc/mmlt.h"

#include <algorithm>

#include "integrators/bidirectional/bdpt.h"
#include "integrators/mcmc/metropolis.h"

namespace tb {

namespace {

// bdpt's parameters that mmlt takes (its light parts and weights).
std::vector<ParamSpec> bdptPartParams() {
    std::vector<ParamSpec> p;
    for (const ParamSpec& s : bdptParams())
        if (s.name != "strategies" && s.name != "strategies_max" && s.name != "vmis") p.push_back(s);
    return p;
}

ParamMap bdptCoreParams(const ParamMap& p) {
    ParamMap m = methodParams(p, bdptPartParams());
    m.set("vmis", "false");  // its scales are measured from bdpt's own independent samples per pixel
    m.set("strategies", "false");
    m.set("strategies_max", "5");
    return m;
}

class Mmlt final : public MarkovChainIntegrator {
public:
    explicit Mmlt(const ParamMap& p) : MarkovChainIntegrator(metropolisFrom(p)), bdpt_(makeBdptStrategies(bdptCoreParams(p))) {}
    std::string name() const override { return "mmlt"; }
    std::string effects() const override { return bdpt_->effects() + " mmlt(multiplexed) first-hit-emission-apart"; }
    uint64_t memoryEstimate(const RenderContext& ctx) const override {
        return MarkovChainIntegrator::memoryEstimate(ctx) + bdpt_->memoryEstimate(ctx);
    }

protected:
    void prepareMethod(const RenderContext& ctx) override { bdpt_->prepare(ctx); }
    void beginMethodPass(const RenderContext& ctx, int pass) override { bdpt_->beginPass(ctx, pass); }
    void reportMethodStats(IntegratorStats& st) const override { bdpt_->reportStats(st); }
    // Two-vertex paths (emission seen directly) apart, as pssmlt's
    // (metropolis.h): chains for paths of 3 .. maxBounces + 2 vertices.
    int depthCount(const RenderContext& ctx) const override { return std::max(1, ctx.maxBounces); }
    bool directEmissionApart() const override { return true; }
    // Path length n = depth + 3; strategy s of n, chosen uniformly by the
    // chain's choice slot, so its value is weighted by n (Hachisuka et al. 2014, eq. 7).
    PathSample path(const RenderContext& ctx, PrimarySamples& x, int depth) const override {
        const int n = depth + 3;
        if (n > ctx.maxBounces + 2) return {};  // --max-bounces 0: emission alone
        const int s = std::min(int(x.get1D(PrimarySamples::kChoiceDim) * float(n)), n - 1), t = n - s;
        const Vec2 uf = x.get2D(dims::kFilm);
        const float W = float(ctx.camera.width()), H = float(ctx.camera.height());
        const float cx = std::min(uf.x * W, std::nextafter(W, 0.0f)), cy = std::min(uf.y * H, std::nextafter(H, 0.0f));
        Sampler sampler(x, x.proposalRng());
        const StrategySample r = bdpt_->strategy(ctx, sampler, cx, cy, s, t);
        return {r.value * float(n), r.x, r.y};
    }

private:
    std::unique_ptr<BdptStrategies> bdpt_;
};

}  // namespace

std::vector<ParamSpec> mmltParams() {
    std::vector<ParamSpec> p = bdptPartParams();
    for (ParamSpec& s : metropolisParams()) p.push_back(s);
    return p;
}
std::unique_ptr<Integrator> makeMmlt(const ParamMap& params) { return std::make_unique<Mmlt>(params); }

}  // namespace tb
