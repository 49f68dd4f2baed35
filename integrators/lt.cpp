#include "lt.h"

#include "../core/subpath.h"

namespace tb {

namespace {

class LightTracer final : public Integrator {
public:
    std::string name() const override { return "lt"; }
    void prepare(const RenderContext& ctx) override {
        // A light subpath holds at most kMaxPathVertices vertices (core/subpath.h).
        if (ctx.maxBounces + 2 > kMaxPathVertices) throw ParamError("lt supports --max-bounces up to 64");
        specular_ = ctx.scene.features().specular() || ctx.forced.specular;
    }
    // The driver's splat buffers: at most one splat per light vertex per sample, kept for a pass.
    uint64_t memoryEstimate(const RenderContext& ctx) const override {
        return uint64_t(ctx.camera.width()) * ctx.camera.height() * uint64_t(ctx.maxBounces + 1) * sizeof(Splat);
    }
    std::string effects() const override {
        return std::string("light-paths-to-camera") + (specular_ ? " specular-paths" : " diffuse-only-paths");
    }
    float sample(const RenderContext& ctx, int, int, Rng& rng, SampleSink& sink) const override {
        thread_local Subpath light;
        lightSubpath(ctx, rng, ctx.maxBounces + 1, specular_, light);
        for (int s = 1; s <= light.size; ++s) {
            const CameraSplat c = connectToCamera(ctx, light, s);
            if (c.value > 0) sink.splat(0, c.x, c.y, c.value);
        }
        return 0;
    }

private:
    bool specular_ = true;
};

}  // namespace

std::vector<ParamSpec> lightTracerParams() { return {}; }
std::unique_ptr<Integrator> makeLightTracer(const ParamMap&) { return std::make_unique<LightTracer>(); }

}  // namespace tb
