#include "integrators/mcmc/pssmlt.h"

#include "integrators/mcmc/metropolis.h"
#include "integrators/path/pt.h"

namespace tb {

namespace {

class Pssmlt final : public MarkovChainIntegrator {
public:
    // pt without the emission seen at the first hit: the driver estimates it
    // apart (metropolis.h), in media with a ratio-tracked transmittance.
    explicit Pssmlt(const ParamMap& p)
        : MarkovChainIntegrator(metropolisFrom(p)), ptParams_(methodParams(p, pathTracerParams())),
          pt_(makePathTracerWithoutDirectEmission(ptParams_)) {
        directMajorant_ = parseMajorantMode(ptParams_.getString("majorant"));  // pt's constructor has checked it
    }
    std::string name() const override { return "pssmlt"; }
    std::string effects() const override { return pt_->effects() + " pssmlt(kelemen) first-hit-emission-apart"; }
    uint64_t memoryEstimate(const RenderContext& ctx) const override {
        return MarkovChainIntegrator::memoryEstimate(ctx) + pt_->memoryEstimate(ctx);
    }

protected:
    void prepareMethod(const RenderContext& ctx) override { pt_->prepare(ctx); }
    bool directEmissionApart() const override { return true; }
    void beginMethodPass(const RenderContext& ctx, int pass) override { pt_->beginPass(ctx, pass); }
    void reportMethodStats(IntegratorStats& st) const override { pt_->reportStats(st); }
    // One pt sample from the chain's numbers: the film slot picks the pixel
    // and the offset in it, then pt draws as it always does.
    PathSample path(const RenderContext& ctx, PrimarySamples& x, int) const override {
        x.setFilmPixels(ctx.camera.width(), ctx.camera.height());
        const Vec2 offset = x.get2D(dims::kFilm);
        const int px = x.filmPixelX(), py = x.filmPixelY();
        Sampler sampler(x, x.proposalRng());
        thread_local std::vector<Splat> unused;
        SampleSink sink(ctx.camera.width(), ctx.camera.height(), &unused);
        const float L = pt_->sample(ctx, px, py, sampler, sink);
        return {L, float(px) + offset.x, float(py) + offset.y};
    }

private:
    ParamMap ptParams_;
    std::unique_ptr<Integrator> pt_;
};

}  // namespace

std::vector<ParamSpec> pssmltParams() {
    std::vector<ParamSpec> p = pathTracerParams();
    for (ParamSpec& s : metropolisParams()) p.push_back(s);
    return p;
}
std::unique_ptr<Integrator> makePssmlt(const ParamMap& params) { return std::make_unique<Pssmlt>(params); }

}  // namespace tb
