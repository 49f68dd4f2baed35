#include "integrators/bidirectional/lt.h"

#include <cmath>
#include <stdexcept>

#include "integrators/bidirectional/emission_mis.h"
#include "core/lights/emission.h"
#include "core/lights/image_emission.h"
#include "core/lights/light_sampler.h"
#include "integrators/bidirectional/subpath.h"

namespace tb {

namespace {

class LightTracer final : public Integrator {
public:
    explicit LightTracer(const ParamMap& p)
        : emissionKind_(lightPathsFrom(p)),
          emissionMode_(parseEmissionMode(p.getString("emission"), "emission")) {}
    std::string name() const override { return "lt"; }
    void prepare(const RenderContext& ctx) override {
        // A light subpath holds at most kMaxPathVertices vertices (integrators/bidirectional/subpath.h).
        if (ctx.maxBounces + 2 > kMaxPathVertices) throw ParamError("lt supports --max-bounces up to 64");
        specular_ = ctx.scene.features().specular() || ctx.forced.specular;
        media_ = !ctx.scene.media().empty();
        emission_ = std::make_unique<EmissionDistribution>(ctx.scene);
        multipleLights_ = ctx.scene.lightCount() > 1;
    }
    void beginPass(const RenderContext& ctx, int pass) override {
        // Inside the first pass, so that the estimate's time counts.
        if (pass == 0 && emissionKind_ == EmissionKind::Image && multipleLights_) {
            const LightSampler tree(ctx.scene, LightSamplerKind::Tree);
            emission_ = imageDrivenEmission(ctx, tree, 16384, 0.1f);
        }
        if (emissionMode_ == EmissionMode::Footprint && (pass == 0 || !footprint_.builtFor(ctx.camera)))
            footprint_.build(ctx.scene, ctx.camera);
    }
    // The driver's splat buffers: at most one splat per light vertex per sample, kept for a pass.
    uint64_t memoryEstimate(const RenderContext& ctx) const override {
        return uint64_t(ctx.camera.width()) * ctx.camera.height() * uint64_t(ctx.maxBounces + 1) * sizeof(Splat) +
               (emissionMode_ == EmissionMode::Footprint ? EmissionFootprint::bytesFor(ctx.camera.width(), ctx.camera.height()) : 0);
    }
    std::string effects() const override {
        std::string e = std::string("light-paths-to-camera") + (specular_ ? " specular-paths" : " diffuse-only-paths");
        if (emissionMode_ != EmissionMode::Light) e += " camera-ray";
        if (multipleLights_) e += std::string(" light-paths(") + emissionName(emissionKind_) + ")";
        if (media_) e += " media(medium-vertices, delta+ratio-tracking)";
        return e + " emission(" + emissionModeName(emissionMode_) + ")";
    }
    void reportStats(IntegratorStats& st) const override {
        if (emission_) reportLightPaths(*emission_, st);
        st.text["emission"] = emissionModeName(emissionMode_);
        if (emissionMode_ != EmissionMode::Footprint) return;
        footprint_.report(st);
    }
    float sample(const RenderContext& ctx, int px, int py, Sampler& sampler, SampleSink& sink) const override {
        thread_local Subpath light, camera;
        thread_local PathDensities dens;
        lightSubpath(ctx, sampler, ctx.maxBounces + 1, specular_, light,
                     emission_->kind() == EmissionKind::Power ? nullptr : emission_.get());
        float L = 0;
        const bool cameraRay = emissionMode_ != EmissionMode::Light;
        if (cameraRay) {
            // Drawn after the light path, so that the light paths are those of emission=light.
            const Vec2 uf = sampler.get2D(dims::kFilm);
            cameraSubpath(ctx, float(px) + uf.x, float(py) + uf.y, sampler, 2, specular_, camera);
            if (camera.size == 2) L = cameraEmission(ctx, float(px) + 0.5f, float(py) + 0.5f, sampler, camera, dens);
        }
        for (int s = 1; s <= light.size; ++s) {
            // Not traced where the footprint model gives the (1, 1) splat weight 0 (kappa = inf).
            if (s == 1 && emissionMode_ == EmissionMode::Footprint && footprint_.cameraOnlyAt(ctx.camera, light.v[0].p)) continue;
            const CameraSplat c = connectToCamera(ctx, light, s, &sampler.rng());
            if (!(c.value > 0)) continue;
            float w = 1;
            if (s == 1 && cameraRay) w = twoVertexMis(ctx, light, 1, camera, c.x, c.y, dens);
            sink.splat(0, c.x, c.y, w * c.value);
        }
        return L;
    }

private:
    float twoVertexMis(const RenderContext& ctx, const Subpath& light, int s, const Subpath& camera, float x, float y,
                       PathDensities& dens) const {
        if (emissionMode_ == EmissionMode::Camera || emissionMode_ == EmissionMode::Light)
            return twoVertexWeight(dens, s, emissionMode_, 2, 1);
        if (emissionMode_ == EmissionMode::Footprint && !footprint_.builtFor(ctx.camera))
            throw std::logic_error("lt: footprint table not built (beginPass not called)");
        connectionDensities(ctx, light, s, camera, 2 - s, dens);
        // Vertex 0 of the camera strategy: the density the light paths give it.
        if (s == 0 && emission_->kind() != EmissionKind::Power) dens.pL[0] = emission_->pdfA(camera.v[1].prim);
        // veach: the power heuristic over the two strategies lt has.
        return twoVertexWeight(dens, s, emissionMode_, 2,
                               emissionMode_ == EmissionMode::Footprint ? footprint_.kappa(x, y) : 1.0f);
    }

    // The camera strategy s = 0 for emission seen directly (weighted against
    // the (1, 1) splat) or through mirrors and glass (L S+ E: no other strategy
    // of lt or bdpt samples it, weight 1). In media the camera subpath's first
    // segment was delta-tracked (a collision there ends this strategy) and
    // the specular chain's segments take ratio-tracked transmittances.
    float cameraEmission(const RenderContext& ctx, float x, float y, Sampler& sampler, const Subpath& camera,
                         PathDensities& dens) const {
        const PathVertex& v = camera.v[1];
        if (v.inMedium()) return 0;
        if (!v.delta) {
            const float Le = emittedRadiance(*v.material, v.ng, v.wo);
            if (!(Le > 0)) return 0;
            return twoVertexMis(ctx, camera /*unused for s = 0*/, 0, camera, x, y, dens) * v.beta * Le;
        }
        float beta = v.beta;
        Vec3 p = v.p, ng = v.ng, wo = v.wo;
        const Material* m = v.material;
        for (int bounce = 1; bounce <= ctx.maxBounces; ++bounce) {
            // Camera vertex `bounce` (vertex 1 is bounce 0 of the layout).
            const float uLobe = sampler.get1D(dims::camera(bounce - 1, dims::kLobe));
            const Vec2 u = sampler.get2DPolar(dims::camera(bounce - 1, dims::kDirection));
            const auto bs = bsdfSample(*m, ng, wo, uLobe, u, TransportMode::Radiance);
            if (!bs || bs->weight <= 0) return 0;
            beta *= bs->weight;
            const Ray ray = spawnRay(p, ng, bs->wi);
            const auto hit = ctx.scene.intersect(ray);
            if (!hit) return 0;
            if (media_) beta *= transmittanceRatio(ctx.scene.media(), ray.o, ray.d, hit->t, sampler.rng());
            m = &ctx.scene.material(hit->prim);
            p = hit->p, ng = hit->ng, wo = -ray.d;
            if (!m->isDelta()) return beta * emittedRadiance(*m, ng, wo);
        }
        return 0;
    }

    EmissionKind emissionKind_;
    std::unique_ptr<EmissionDistribution> emission_;
    bool multipleLights_ = false;
    EmissionMode emissionMode_;
    bool specular_ = true;
    bool media_ = false;
    EmissionFootprint footprint_;
};

}  // namespace

std::vector<ParamSpec> lightTracerParams() {
    return {lightPathsParam(),
            {"emission", "light", "directly seen emission (two-vertex paths): light, camera, veach or footprint"}};
}
std::unique_ptr<Integrator> makeLightTracer(const ParamMap& p) { return std::make_unique<LightTracer>(p); }

}  // namespace tb
