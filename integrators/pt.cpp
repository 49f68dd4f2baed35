#include "pt.h"

#include "../core/bsdf.h"
#include "../core/light_cache.h"
#include "../core/light_sampler.h"
#include "../core/phase.h"

namespace tb {

namespace {

class PathTracer final : public Integrator {
public:
    explicit PathTracer(const ParamMap& p)
        : nee_(p.getBool("nee")), rr_(p.getBool("rr")), rrDepth_(p.getInt("rr_depth")),
          lightKind_(parseLightSamplerKind(p.getString("light_sampler"), "light_sampler")) {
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

    bool handlesMedia() const override { return true; }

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
                    if (nee_) L += beta * directLightMedium(scene, lights, mi->p, wo, g, uLight, ul, sampler.rng());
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
                if (depth == 0 || !nee_ || (kSpecular && prevDelta)) {
                    L += beta * Le;
                } else {
                    // The light sampler could have produced this point: weigh both (eq. 9.13).
                    const float pdfLightW = lights.pdfA(prevP, prevN, hit->prim) * hit->t * hit->t / dot(hit->ng, wo);
                    L += beta * Le * powerHeuristic(prevPdfW, pdfLightW);
                }
            }
            if (depth >= ctx.maxBounces) break;
            const float uLight = sampler.get1D(dims::camera(depth, dims::kLightChoice));
            const Vec2 ul = sampler.get2D(dims::camera(depth, dims::kLightPoint));
            if (nee_ && !(kSpecular && m.isDelta()))
                L += beta * directLight<kSpecular, kMedia>(scene, lights, *hit, m, wo, uLight, ul, &sampler.rng(), majorant_);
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

    // One light sample, MIS-weighted against BSDF sampling of the same direction.
    template <bool kSpecular, bool kMedia = false>
    static float directLight(const Scene& scene, const LightSampler& lights, const SurfaceHit& hit, const Material& m,
                             Vec3 wo, float uLight, Vec2 u, Rng* rng = nullptr, MajorantMode majorant = MajorantMode::Grid) {
        const LightPoint lp = lights.sampleLightPoint(hit.p, hit.ng, uLight, u);
        if (lp.pdfA <= 0) return 0;
        const Vec3 d = lp.p - hit.p;
        const float dist2 = lengthSquared(d);
        const Vec3 wi = d * (1 / std::sqrt(dist2));
        const float cosL = -dot(lp.ng, wi);
        if (cosL <= 0) return 0;
        const float cosWo = dot(hit.ng, wo), cosWi = dot(hit.ng, wi);
        if (!kSpecular && cosWo * cosWi <= 0) return 0;  // Lambertian: f = R / pi on wo's side
        const float f = kSpecular ? bsdfEval(m, hit.ng, wo, wi, TransportMode::Radiance) : m.R * kInvPi;
        if (f <= 0) return 0;
        const Ray shadow = spawnRayTo(hit.p, hit.ng, lp.p, lp.ng);
        if (scene.occluded(shadow)) return 0;
        float T = 1;
        if constexpr (kMedia) T = transmittanceRatio(scene.media(), shadow.o, shadow.d, shadow.tMax, *rng, majorant);
        const float pdfLightW = lp.pdfA * dist2 / cosL;
        const float pdfBsdfW = kSpecular ? bsdfPdf(m, hit.ng, wo, wi) : std::fabs(cosWi) * kInvPi;
        const float w = powerHeuristic(pdfLightW, pdfBsdfW);
        return f * std::fabs(dot(hit.ng, wi)) * lp.Le * T * w / pdfLightW;
    }

    // Light sample at a medium vertex p: phase function HG(g) instead of a BSDF,
    // transmittance by ratio tracking, MIS against phase sampling (power heuristic).
    float directLightMedium(const Scene& scene, const LightSampler& lights, Vec3 p, Vec3 wo, float g, float uLight, Vec2 u,
                            Rng& rng) const {
        const LightPoint lp = lights.sampleLightPoint(p, Vec3{0, 0, 0}, uLight, u);
        if (lp.pdfA <= 0) return 0;
        const Vec3 d = lp.p - p;
        const float dist2 = lengthSquared(d);
        const Vec3 wi = d * (1 / std::sqrt(dist2));
        const float cosL = -dot(lp.ng, wi);
        if (cosL <= 0) return 0;
        const Vec3 target = offsetRayOrigin(lp.p, lp.ng, -wi);
        const Ray shadow{p, target - p, 1.0f - 1e-4f};
        if (scene.occluded(shadow)) return 0;
        const float T = transmittanceRatio(scene.media(), shadow.o, shadow.d, shadow.tMax, rng, majorant_);
        if (T <= 0) return 0;
        const float f = phaseEval(g, wo, wi);
        const float pdfLightW = lp.pdfA * dist2 / cosL;
        return f * lp.Le * T * powerHeuristic(pdfLightW, f) / pdfLightW;
    }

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
            {"light_sampler", "spatial", "light selection for next-event estimation: spatial (per-cell cache of the lights' importance and visibility), tree (light BVH), power or uniform"},
            {"majorant", "grid", "media: majorant for delta/ratio tracking, grid (3-D DDA over coarse cells) or global"}};
}

std::unique_ptr<Integrator> makePathTracer(const ParamMap& params) { return std::make_unique<PathTracer>(params); }

}  // namespace tb
