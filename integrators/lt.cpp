#include "lt.h"

#include "../core/light_emission.h"
#include "../core/light_sampler.h"
#include "../core/subpath.h"

namespace tb {

namespace {

class LightTracer final : public Integrator {
public:
    explicit LightTracer(const ParamMap& p) : emissionKind_(parseEmissionKind(p.getString("emission"), "emission")) {}
    std::string name() const override { return "lt"; }
    void prepare(const RenderContext& ctx) override {
        specular_ = ctx.scene.features().specular() || ctx.forced.specular;
        emission_ = std::make_unique<EmissionDistribution>(ctx.scene);
        multipleLights_ = ctx.scene.lightCount() > 1;
    }
    void beginPass(const RenderContext& ctx, int pass) override {
        // Inside the first pass, so that the estimate's time counts.
        if (pass == 0 && emissionKind_ == EmissionKind::Image && multipleLights_) {
            const LightSampler tree(ctx.scene, LightSamplerKind::Tree);
            emission_ = std::make_unique<EmissionDistribution>(ctx, tree, 16384, 0.1f);
        }
    }
    void reportStats(IntegratorStats& s) const override {
        if (!emission_) return;
        s.text["emission"] = emissionName(emission_->kind());
        if (emission_->kind() == EmissionKind::Image) {
            s.numbers["emission_estimate_ms"] = emission_->estimateSeconds() * 1e3;
            s.numbers["emission_estimate_paths"] = emission_->estimatePaths();
            s.numbers["emission_lights_for_80_percent"] = emission_->lightsHolding(0.8);
        }
    }
    std::string effects() const override {
        std::string e = std::string("light-paths-to-camera") + (specular_ ? " specular-paths" : " diffuse-only-paths");
        if (multipleLights_) e += std::string(" emission(") + emissionName(emissionKind_) + ")";
        return e;
    }
    float sample(const RenderContext& ctx, int, int, Rng& rng, SampleSink& sink) const override {
        thread_local Subpath light;
        lightSubpath(ctx, rng, ctx.maxBounces + 1, specular_, light,
                     emission_->kind() == EmissionKind::Power ? nullptr : emission_.get());
        for (int s = 1; s <= light.size; ++s) {
            const CameraSplat c = connectToCamera(ctx, light, s);
            if (c.value > 0) sink.splat(0, c.x, c.y, c.value);
        }
        return 0;
    }

private:
    EmissionKind emissionKind_;
    std::unique_ptr<EmissionDistribution> emission_;
    bool multipleLights_ = false;
    bool specular_ = true;
};

}  // namespace

std::vector<ParamSpec> lightTracerParams() {
    return {{"emission", "image", "luminaire choice of light paths: image (estimated contribution) or power"}};
}
std::unique_ptr<Integrator> makeLightTracer(const ParamMap& params) { return std::make_unique<LightTracer>(params); }

}  // namespace tb
