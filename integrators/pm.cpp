#include "pm.h"

#include <atomic>
#include <chrono>
#include <cstdio>

#include "../core/bsdf.h"
#include "../core/light_cache.h"
#include "../core/photon_estimate.h"
#include "../core/specular_bounce.h"
#include "../core/photon_tracer.h"

namespace tb {

namespace {

using Clock = std::chrono::steady_clock;

// Direct light as pt: a light sample weighted by the power heuristic against
// the cosine (BSDF) sample of the same direction (Veach 1997, eq. 9.13); the
// cosine sample is the final-gather ray's first hit (misEmission). Light
// sampling alone has a heavy tail next to a luminaire (G ~ 1 / d^2 at room
// corners of the scene0 furnace), which per-pass error bars do not see.
float directLight(const Scene& scene, const LightSampler& lights, const SurfaceHit& hit, const Material& m, Vec3 wo,
                  Sampler& sampler, int bounce) {
    const float uL = sampler.get1D(dims::camera(bounce, dims::kLightChoice));
    const Vec2 u = sampler.get2D(dims::camera(bounce, dims::kLightPoint));
    const LightPoint lp = lights.sampleLightPoint(hit.p, hit.ng, uL, u);
    if (lp.pdfA <= 0) return 0;
    const Vec3 d = lp.p - hit.p;
    const float dist2 = lengthSquared(d);
    const Vec3 wi = d * (1 / std::sqrt(dist2));
    const float cosL = -dot(lp.ng, wi);
    if (cosL <= 0 || dot(hit.ng, wo) * dot(hit.ng, wi) <= 0) return 0;
    if (scene.occluded(spawnRayTo(hit.p, hit.ng, lp.p, lp.ng))) return 0;
    const float cosI = std::fabs(dot(hit.ng, wi));
    const float pdfLightW = lp.pdfA * dist2 / cosL;
    const float w = powerHeuristic(pdfLightW, cosI * kInvPi);
    return m.R * kInvPi * cosI * lp.Le * w / pdfLightW;
}

// Emission found by the cosine sample from a diffuse vertex, weighted against
// light sampling from `from` (the diffuse vertex). Returns Le * w; the caller
// multiplies by the sample's weight R.
float misEmission(const Scene& scene, const LightSampler& lights, const SurfaceHit& from, const SurfaceHit& h, Vec3 w,
                  float cosPdfW) {
    const float Le = emittedRadiance(scene.material(h.prim), h.ng, w);
    if (Le <= 0) return 0;
    const float pdfLightW = lights.pdfA(from.p, from.ng, h.prim) * h.t * h.t / dot(h.ng, w);
    return Le * powerHeuristic(cosPdfW, pdfLightW);
}

class PhotonMapper final : public Integrator {
public:
    explicit PhotonMapper(const ParamMap& p)
        : photons_(p.getInt("photons")),
          causticPhotons_(p.getInt("caustic_photons")),
          k_(p.getInt("k")),
          maxRadiusParam_(p.getFloat("max_radius")),
          gather_(p.getBool("gather")),
          visualize_(p.getString("visualize") == "photons"),
          lightKind_(parseLightSamplerKind(p.getString("light_sampler"), "light_sampler")) {
        try {
            kernel_ = parsePhotonKernel(p.getString("kernel"));
            indexKind_ = parsePhotonIndexKind(p.getString("index"));
        } catch (const std::invalid_argument& e) {
            throw ParamError(std::string("pm: ") + e.what());
        }
        if (photons_ < 0 || causticPhotons_ < 0) throw ParamError("pm: photons and caustic_photons must be >= 0");
        if (k_ < 1) throw ParamError("pm: k must be >= 1");
        if (!(maxRadiusParam_ >= 0)) throw ParamError("pm: max_radius must be >= 0");
        const std::string v = p.getString("visualize");
        if (v != "none" && v != "photons") throw ParamError("pm: visualize '" + v + "' (valid: none, photons)");
        global_ = PhotonMap(indexKind_);
        caustic_ = PhotonMap(indexKind_);
    }

    std::string name() const override { return "pm"; }
    std::vector<std::string> extraLayers() const override {
        return visualize_ ? std::vector<std::string>{"photons"} : std::vector<std::string>{};
    }

    void prepare(const RenderContext& ctx) override {
        specular_ = ctx.scene.features().specular() || ctx.forced.specular;
        causticMap_ = ctx.scene.features().specular() && causticPhotons_ > 0;
        maxRadius_ = maxRadiusParam_ > 0 ? maxRadiusParam_ : 0.1f * smallestExtent(ctx.scene);
        // Gathering reads the global map one event later than the first diffuse vertex.
        globalMaxK_ = ctx.maxBounces - (gather_ ? 2 : 1);
        causticMaxK_ = ctx.maxBounces - 1;
        lights_ = std::make_unique<LightSampler>(ctx.scene, lightKind_);
    }

    std::string effects() const override {
        std::string e = std::string("photon-maps=global") + (causticMap_ ? "+caustic" : "") +
                        (gather_ ? " final-gather" : " global-map-direct") + " nee kernel=" + photonKernelName(kernel_) +
                        " index=" + photonIndexName(indexKind_);
        e += specular_ ? " specular-paths" : " diffuse-only-paths";
        if (lights_) e += lights_->effect();
        return e;
    }

    void beginPass(const RenderContext& ctx, int pass) override {
        PhotonTraceSettings s;
        s.specular = specular_;
        s.count = globalMaxK_ >= 0 ? photons_ : 0;
        s.stream = kPhotonStreamBase + 2 * uint64_t(pass);
        s.maxStoredBounces = globalMaxK_;
        auto t0 = Clock::now();
        PhotonTraceResult g = tracePhotons(ctx, s);
        traceSeconds_ += std::chrono::duration<double>(Clock::now() - t0).count();
        emitted_ += g.emitted, photonRays_ += g.rays;
        storedGlobal_ += g.photons.size();
        global_.build(std::move(g.photons));
        buildSeconds_ += global_.buildSeconds();
        if (causticMap_ && causticMaxK_ >= 1) {
            s.count = causticPhotons_;
            s.stream = kPhotonStreamBase + 2 * uint64_t(pass) + 1;
            s.maxStoredBounces = causticMaxK_;
            s.causticOnly = true;
            t0 = Clock::now();
            PhotonTraceResult c = tracePhotons(ctx, s);
            traceSeconds_ += std::chrono::duration<double>(Clock::now() - t0).count();
            emitted_ += c.emitted, photonRays_ += c.rays;
            storedCaustic_ += c.photons.size();
            caustic_.build(std::move(c.photons));
            buildSeconds_ += caustic_.buildSeconds();
        }
        ++passes_;
        bytes_ = std::max(bytes_, global_.bytes() + caustic_.bytes());
    }

    float sample(const RenderContext& ctx, int px, int py, Sampler& sampler, SampleSink& sink) const override {
        const Vec2 uf = sampler.get2D(dims::kFilm);
        Ray ray = ctx.camera.generateRay(float(px) + uf.x, float(py) + uf.y);
        const Scene& scene = ctx.scene;
        const int N = ctx.maxBounces;
        thread_local std::vector<PhotonNeighbor> scratch;
        uint64_t queries = 0;
        auto t0 = Clock::now();
        float L = 0, beta = 1;
        for (int d = 0;; ++d) {
            const auto hit = scene.intersect(ray);
            if (!hit) break;
            const Material& m = scene.material(hit->prim);
            const Vec3 wo = -ray.d;
            L += beta * emittedRadiance(m, hit->ng, wo);  // every event so far was specular
            if (d >= N) break;
            if (specular_ && m.isDelta()) {
                if (!followSpecularBounce(m, *hit, wo, sampler, d, beta, ray)) break;
                continue;
            }
            // First diffuse vertex, after d specular events.
            const Vec3 n = dot(hit->ng, wo) > 0 ? hit->ng : -hit->ng;
            L += beta * directLight(scene, *lights_, *hit, m, wo, sampler, d);
            if (causticMap_) {
                ++queries;
                L += beta * m.R * kInvPi *
                     photonDensityKnn(caustic_, {hit->p, n, N - 1 - d, false}, k_, maxRadius_, kernel_, scratch);
            }
            if (visualize_) {
                ++queries;
                sink.addPixel(1, photonDensityKnn(global_, {hit->p, n, N - 1 - d, false}, k_, maxRadius_, kernel_, scratch));
            }
            if (!gather_) {
                ++queries;
                // Direct and caustic photons are left out: light sampling and the caustic map
                // estimate those (without a caustic map, only direct photons have the flag).
                L += beta * m.R * kInvPi *
                     photonDensityKnn(global_, {hit->p, n, N - 1 - d, true}, k_, maxRadius_, kernel_, scratch);
            }
            L += beta * m.R * cosineBounce(ctx, *hit, wo, d, sampler, scratch, queries);
            break;
        }
        const auto ns = uint64_t(std::chrono::duration<double, std::nano>(Clock::now() - t0).count());
        if (queries) queries_ += queries;
        sampleNanos_ += ns;
        return L;
    }

    void reportStats(IntegratorStats& st) const override {
        st.text["maps"] = std::string("global") + (causticMap_ ? "+caustic" : " (no caustic map: no mirrors or glass)");
        st.numbers["passes"] = double(passes_);
        st.numbers["photons_emitted"] = double(emitted_);
        st.numbers["photon_rays"] = double(photonRays_);
        st.numbers["global_map_photons_per_pass"] = passes_ ? double(storedGlobal_) / passes_ : 0;
        st.numbers["caustic_map_photons_per_pass"] = passes_ ? double(storedCaustic_) / passes_ : 0;
        st.numbers["photon_trace_s"] = traceSeconds_;
        st.numbers["photons_per_s"] = traceSeconds_ > 0 ? double(emitted_) / traceSeconds_ : 0;
        st.numbers["map_build_s"] = buildSeconds_;
        st.numbers["map_queries"] = double(queries_.load());
        st.numbers["camera_sample_s_cpu"] = double(sampleNanos_.load()) * 1e-9;
        const double stored = double(global_.size() + caustic_.size());
        st.numbers["map_bytes"] = double(bytes_);
        st.numbers["bytes_per_photon"] = stored > 0 ? double(global_.bytes() + caustic_.bytes()) / stored : 0;
        st.numbers["k"] = k_;
        st.numbers["max_radius_m"] = maxRadius_;
        st.text["kernel"] = photonKernelName(kernel_);
        st.text["index"] = photonIndexName(indexKind_);
        if (lights_) reportLightSampler(*lights_, st);
    }

    uint64_t memoryEstimate(const RenderContext& ctx) const override {
        const int maxK = std::max(ctx.maxBounces - 1, 0);
        const double stored = double(photons_) * storedPerEmittedBound(ctx.scene, maxK) +
                              (ctx.scene.features().specular() ? double(causticPhotons_) : 0);
        return uint64_t(stored * kPhotonBytesEstimate);
    }

private:
    // One cosine bounce from the first diffuse vertex (event d): the luminaire it
    // hits directly (MIS with light sampling) and, with final gathering, the
    // global map's estimate at the diffuse vertex it reaches through specular
    // chains. Returns the incident-radiance estimate divided by R (the caller's
    // f cos / pdf = R).
    float cosineBounce(const RenderContext& ctx, const SurfaceHit& hit, Vec3 wo, int d, Sampler& sampler,
                       std::vector<PhotonNeighbor>& scratch, uint64_t& queries) const {
        const Scene& scene = ctx.scene;
        const int N = ctx.maxBounces;
        const auto bs = sampleDiffuse(1.0f, hit.frame, wo, sampler.get2DPolar(dims::camera(d, dims::kDirection)));
        if (!bs) return 0;
        Ray ray = spawnRay(hit.p, hit.ng, bs->wi);
        float beta = 1, Li = 0;
        for (int d2 = d + 1; d2 <= N; ++d2) {
            const auto h = scene.intersect(ray);
            if (!h) break;
            const Material& m = scene.material(h->prim);
            const Vec3 w = -ray.d;
            if (d2 == d + 1) Li += misEmission(scene, *lights_, hit, *h, w, bs->pdfW);
            if (!gather_ || d2 >= N) break;
            if (specular_ && m.isDelta()) {
                if (!followSpecularBounce(m, *h, w, sampler, d2, beta, ray)) break;
                continue;
            }
            ++queries;
            const Vec3 n = dot(h->ng, w) > 0 ? h->ng : -h->ng;
            Li += beta * m.R * kInvPi * photonDensityKnn(global_, {h->p, n, N - 1 - d2, false}, k_, maxRadius_, kernel_, scratch);
            break;
        }
        return Li;
    }

    int photons_, causticPhotons_, k_;
    float maxRadiusParam_, maxRadius_ = 0.3f;
    bool gather_, visualize_;
    LightSamplerKind lightKind_;
    std::unique_ptr<LightSampler> lights_;
    PhotonKernel kernel_ = PhotonKernel::Epanechnikov;
    PhotonIndexKind indexKind_ = PhotonIndexKind::Flann;
    bool specular_ = true, causticMap_ = false;
    int globalMaxK_ = 0, causticMaxK_ = 0;
    PhotonMap global_, caustic_;
    int passes_ = 0;
    int64_t emitted_ = 0;
    uint64_t photonRays_ = 0, storedGlobal_ = 0, storedCaustic_ = 0, bytes_ = 0;
    double traceSeconds_ = 0, buildSeconds_ = 0;
    mutable std::atomic<uint64_t> queries_{0}, sampleNanos_{0};
};

}  // namespace

std::vector<ParamSpec> photonMapperParams() {
    return {{"photons", "50000", "photons emitted per pass for the global map"},
            {"caustic_photons", "50000", "photons emitted per pass for the caustic map (scenes with mirrors or glass)"},
            {"k", "50", "nearest photons per radiance estimate"},
            {"max_radius", "0", "search radius cap in m (0: 0.1 x the smallest extent of the scene's bounds)"},
            {"kernel", "epanechnikov", "density kernel: box, cone or epanechnikov"},
            {"gather", "true", "final gathering (false: read the global map at the first diffuse hit)"},
            {"visualize", "none", "photons: also write NAME.photons.exr (photon flux density)"},
            {"index", "flann", "photon map k-d tree: flann or nanoflann"},
            {"light_sampler", "spatial", "light selection for direct light: spatial, tree, power or uniform (as pt)"}};
}

std::unique_ptr<Integrator> makePhotonMapper(const ParamMap& params) { return std::make_unique<PhotonMapper>(params); }

}  // namespace tb
