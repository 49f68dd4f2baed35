#include "integrators/path/pt.h"

#include "core/scene/bsdf.h"
#include "core/lights/direct_light.h"
#include "core/lights/light_cache.h"

namespace tb {

namespace {

class PathTracer final : public Integrator {
public:
    // firstHitEmission = false leaves out the emission seen at the first hit
    // (a method that estimates it apart: pssmlt).
    explicit PathTracer(const ParamMap& p, bool firstHitEmission = true)
        : firstHitEmission_(firstHitEmission), nee_(p.getBool("nee")), rr_(p.getBool("rr")), rrDepth_(p.getInt("rr_depth")),
          lightKind_(lightSamplerFrom(p)) {
        try {
            majorant_ = parseMajorantMode(p.getString("majorant"));
        } catch (const std::invalid_argument& e) {
            throw ParamError(std::string("pt: ") + e.what());
        }
    }

    std::string name() const override { return "pt"; }

    void prepare(const RenderContext& ctx) override {
        specular_ = ctx.scene.features().specular() || ctx.forced.specular;
        media_ = ctx.scene.features().media || ctx.forced.media;
        lights_ = std::make_unique<LightSampler>(ctx.scene, lightKind_);
    }

    void reportStats(IntegratorStats& s) const override {
        if (!lights_) return;
        reportLightSampler(*lights_, s);
    }

    std::string effects() const override {
        std::string e = nee_ ? "nee+mis(power)" : "bsdf-sampling-only";
        e += specular_ ? " specular-paths" : " diffuse-only-paths";
        if (rr_) e += " russian-roulette";
        if (nee_ && lights_) e += lights_->effect();
        if (media_) e += std::string(" media(delta+ratio-tracking, majorant=") + (majorant_ == MajorantMode::Grid ? "grid)" : "global)");
        return e;
    }

    float sample(const RenderContext& ctx, int px, int py, Sampler& sampler, SampleSink&) const override {
        const Vec2 uf = sampler.get2D(dims::kFilm);
        const Ray ray = ctx.camera.generateRay(float(px) + uf.x, float(py) + uf.y);
        if (media_) return specular_ ? Li<true, true>(ctx, ray, sampler) : Li<false, true>(ctx, ray, sampler);
        return specular_ ? Li<true>(ctx, ray, sampler) : Li<false>(ctx, ray, sampler);
    }

private:
    // kSpecular = false compiles out the delta-material branches (the scene has none).
    // kMedia = false compiles out participating media (the scene has no 'v'): delta
    // tracking of each segment, medium vertices (phase sampling, NEE with ratio-tracked
    // transmittance), each a bounce for --max-bounces.
    template <bool kSpecular, bool kMedia = false>
    float Li(const RenderContext& ctx, Ray ray, Sampler& sampler) const {
        const Scene& scene = ctx.scene;
        const LightSampler& lights = *lights_;
        float L = 0, beta = 1, prevPdfW = 0;
        Vec3 prevP, prevN;  // the previous vertex, where the light sampler would have chosen (n = 0 in a medium)
        bool prevDelta = false;
        for (int depth = 0;; ++depth) {
            const auto hit = scene.intersect(ray);
            if constexpr (kMedia) {
                const auto mi = sampleCollision(scene.media(), ray, hit ? hit->t : INFINITY, sampler.rng(), majorant_);
                if (mi) {  // a real collision: the density T sigma_t leaves weight albedo
                    if (depth >= ctx.maxBounces) break;
                    beta *= mi->medium->albedo();
                    if (beta <= 0) break;
                    const Vec3 wo = -ray.d;
                    const float g = mi->medium->g();
                    const float uLight = sampler.get1D(dims::camera(depth, dims::kLightChoice));
                    const Vec2 ul = sampler.get2D(dims::camera(depth, dims::kLightPoint));
                    if (nee_) L += beta * sampleLdMedium<true>(scene, lights, mi->p, wo, g, uLight, ul, sampler.rng(), majorant_);
                    const Vec2 u = sampler.get2D(dims::camera(depth, dims::kDirection));
                    const PhaseSample ps = samplePhase(g, wo, u);  // weight p / pdf = 1
                    prevPdfW = ps.pdfW;
                    prevDelta = false;
                    prevP = mi->p, prevN = Vec3{0, 0, 0};
                    if (rr_ && depth + 1 >= rrDepth_) {
                        const float q = std::min(1.0f, beta);
                        if (sampler.get1D(dims::camera(depth, dims::kRoulette)) >= q) break;
                        beta /= q;
                    }
                    ray = {mi->p, ps.wi, INFINITY};
                    continue;
                }
            }
            if (!hit) break;
            const Material& m = scene.material(hit->prim);
            const Vec3 wo = -ray.d;
            if (const float Le = emittedRadiance(m, hit->ng, wo); Le > 0) {
                if (depth == 0) {
                    if (firstHitEmission_) L += beta * Le;
                } else if (!nee_ || (kSpecular && prevDelta)) {
                    L += beta * Le;
                } else {
                    // The light sampler could have produced this point: weigh both (eq. 9.13).
                    L += beta * Le * scatterWeight(lights, prevP, prevN, *hit, wo, prevPdfW);
                }
            }
            if (depth >= ctx.maxBounces) break;
            const float uLight = sampler.get1D(dims::camera(depth, dims::kLightChoice));
            const Vec2 ul = sampler.get2D(dims::camera(depth, dims::kLightPoint));
            if (nee_ && !(kSpecular && m.isDelta()))
                L += beta * sampleLd<kSpecular, kMedia>(scene, lights, *hit, m, wo, uLight, ul, &sampler.rng(), majorant_);
            const float uLobe = sampler.get1D(dims::camera(depth, dims::kLobe));
            const Vec2 u = sampler.get2DPolar(dims::camera(depth, dims::kDirection));
            const auto bs = kSpecular ? bsdfSample(m, hit->ng, wo, uLobe, u, TransportMode::Radiance)
                                      : sampleDiffuse(m.R, hit->frame, wo, u);
            if (!bs || bs->weight <= 0) break;
            beta *= bs->weight;
            prevPdfW = bs->pdfW;
            prevDelta = bs->delta;
            prevP = hit->p, prevN = hit->ng;
            if (rr_ && depth + 1 >= rrDepth_) {
                const float q = std::min(1.0f, beta);
                if (sampler.get1D(dims::camera(depth, dims::kRoulette)) >= q) break;
                beta /= q;
            }
            // Lambertian reflection leaves on wo's side; delta lobes may refract.
            ray = kSpecular ? spawnRay(hit->p, hit->ng, bs->wi)
                            : spawnRayOnSide(hit->p, dot(hit->ng, wo) > 0 ? hit->ng : -hit->ng, bs->wi);
        }
        return L;
    }

    bool firstHitEmission_;
    bool nee_, rr_;
    int rrDepth_;
    LightSamplerKind lightKind_;
    std::unique_ptr<LightSampler> lights_;
    bool specular_ = true;
    bool media_ = false;
    MajorantMode majorant_ = MajorantMode::Grid;
};

}  // namespace

std::vector<ParamSpec> pathTracerParams() {
    return {{"nee", "true", "next-event estimation with MIS (false: BSDF sampling only)"},
            {"rr", "false", "Russian roulette"},
            {"rr_depth", "3", "first bounce at which Russian roulette may end a path"},
            lightSamplerParam(),
            {"majorant", "grid", "media: majorant for delta/ratio tracking, grid (3-D DDA over coarse cells) or global"}};
}

std::unique_ptr<Integrator> makePathTracer(const ParamMap& params) { return std::make_unique<PathTracer>(params); }
std::unique_ptr<Integrator> makePathTracerWithoutDirectEmission(const ParamMap& params) {
    return std::make_unique<PathTracer>(params, false);
}

}  // namespace tb
