#include "vpm.h"

#include <atomic>
#include <chrono>

#include "../core/bsdf.h"
#include "../core/light_cache.h"
#include "../core/phase.h"
#include "../core/photon_estimate.h"
#include "../core/specular_bounce.h"
#include "../core/volume_photon_tracer.h"

namespace tb {

namespace {

using Clock = std::chrono::steady_clock;

enum class VolumeEstimator { Collision, March };

class VolumetricPhotonMapper final : public Integrator {
public:
    explicit VolumetricPhotonMapper(const ParamMap& p)
        : photons_(p.getInt("photons")),
          volumePhotons_(p.getInt("volume_photons")),
          k_(p.getInt("k")),
          maxRadiusParam_(p.getFloat("max_radius")),
          step_(p.getFloat("step")),
          lightKind_(parseLightSamplerKind(p.getString("light_sampler"), "light_sampler")) {
        const std::string e = p.getString("estimator");
        if (e == "collision") estimator_ = VolumeEstimator::Collision;
        else if (e == "march") estimator_ = VolumeEstimator::March;
        else throw ParamError("vpm: estimator '" + e + "' (valid: collision, march)");
        try {
            majorant_ = parseMajorantMode(p.getString("majorant"));
        } catch (const std::invalid_argument& x) {
            throw ParamError(std::string("vpm: ") + x.what());
        }
        if (photons_ < 0 || volumePhotons_ < 0) throw ParamError("vpm: photons and volume_photons must be >= 0");
        if (k_ < 1) throw ParamError("vpm: k must be >= 1");
        if (!(maxRadiusParam_ >= 0)) throw ParamError("vpm: max_radius must be >= 0");
        if (!(step_ > 0)) throw ParamError("vpm: step must be > 0");
    }

    std::string name() const override { return "vpm"; }
    bool handlesMedia() const override { return true; }

    void prepare(const RenderContext& ctx) override {
        media_ = ctx.scene.features().media;
        specular_ = ctx.scene.features().specular() || ctx.forced.specular;
        maxRadius_ = maxRadiusParam_ > 0 ? maxRadiusParam_ : 0.1f * smallestExtent(ctx.scene);
        maxK_ = ctx.maxBounces - 1;
        lights_ = std::make_unique<LightSampler>(ctx.scene, lightKind_);
    }

    std::string effects() const override {
        std::string e = "photon-maps=surface";
        if (media_) {
            e += std::string("+volume estimator=") + (estimator_ == VolumeEstimator::Collision ? "collision" : "march");
            if (estimator_ == VolumeEstimator::March) e += " step=" + std::to_string(step_);
            e += std::string(" majorant=") + (majorant_ == MajorantMode::Grid ? "grid" : "global");
        }
        e += " nee+cosine-mis surface-map-direct";
        e += specular_ ? " specular-paths" : " diffuse-only-paths";
        if (lights_) e += lights_->effect();
        return e;
    }

    void beginPass(const RenderContext& ctx, int pass) override {
        VolumePhotonTraceSettings s;
        s.maxStoredBounces = maxK_;
        s.majorant = majorant_;
        s.count = maxK_ >= 0 ? photons_ : 0;
        s.stream = kPhotonStreamBase + 2 * uint64_t(pass);
        s.storeVolume = false;
        auto t0 = Clock::now();
        VolumePhotonTraceResult r = traceVolumePhotons(ctx, s);
        traceSeconds_ += std::chrono::duration<double>(Clock::now() - t0).count();
        emitted_ += r.emitted, photonRays_ += r.rays, storedSurface_ += r.surface.size();
        surface_.build(std::move(r.surface));
        buildSeconds_ += surface_.buildSeconds();
        if (media_) {
            s.count = maxK_ >= 1 ? volumePhotons_ : 0;
            s.stream = kPhotonStreamBase + 2 * uint64_t(pass) + 1;
            s.storeVolume = true, s.storeSurface = false;
            t0 = Clock::now();
            VolumePhotonTraceResult v = traceVolumePhotons(ctx, s);
            traceSeconds_ += std::chrono::duration<double>(Clock::now() - t0).count();
            emitted_ += v.emitted, photonRays_ += v.rays, storedVolume_ += v.volume.size();
            volume_.build(std::move(v.volume));
            buildSeconds_ += volume_.buildSeconds();
            volumeBuildSeconds_ += volume_.buildSeconds();
        }
        ++passes_;
        bytes_ = std::max(bytes_, surface_.bytes() + volume_.bytes());
    }

    float sample(const RenderContext& ctx, int px, int py, Sampler& sampler, SampleSink&) const override {
        const Vec2 uf = sampler.get2D(dims::kFilm);
        Ray ray = ctx.camera.generateRay(float(px) + uf.x, float(py) + uf.y);
        const Scene& scene = ctx.scene;
        const int N = ctx.maxBounces;
        thread_local std::vector<PhotonNeighbor> scratch;
        uint64_t queries = 0;
        float L = 0, beta = 1;
        for (int d = 0;; ++d) {
            const auto hit = scene.intersect(ray);
            const float tHit = hit ? hit->t : INFINITY;
            if (media_) {
                if (estimator_ == VolumeEstimator::Collision) {
                    const auto mi = sampleCollision(scene.media(), ray, tHit, sampler.rng(), majorant_);
                    if (mi) {
                        if (d < N) L += beta * mi->medium->albedo() * inScattered(ctx, *mi, -ray.d, d, sampler, scratch, queries);
                        break;
                    }
                } else {
                    float T = 1;
                    L += beta * march(ctx, ray, tHit, d, sampler, scratch, queries, &T);
                    beta *= T;
                    if (d >= N) break;
                }
            }
            if (!hit) break;
            const Material& m = scene.material(hit->prim);
            const Vec3 wo = -ray.d;
            L += beta * emittedRadiance(m, hit->ng, wo);  // every event so far was specular
            if (d >= N) break;
            if (m.isDelta()) {
                if (!followSpecularBounce(m, *hit, wo, sampler, d, beta, ray)) break;
                continue;
            }
            const Vec3 n = dot(hit->ng, wo) > 0 ? hit->ng : -hit->ng;
            L += beta * surfaceDirect(scene, *hit, m, wo, sampler, d);
            ++queries;
            L += beta * m.R * kInvPi *
                 photonDensityKnn(surface_, {hit->p, n, N - 1 - d, true}, k_, maxRadius_, PhotonKernel::Epanechnikov, scratch);
            break;
        }
        if (queries) queries_ += queries;
        return L;
    }

    void reportStats(IntegratorStats& st) const override {
        st.text["maps"] = media_ ? "surface+volume" : "surface (no medium: no volume map)";
        st.text["estimator"] = estimator_ == VolumeEstimator::Collision ? "collision" : "march";
        st.text["majorant"] = majorant_ == MajorantMode::Grid ? "grid" : "global";
        st.numbers["passes"] = passes_;
        st.numbers["photons_emitted"] = double(emitted_);
        st.numbers["photon_rays"] = double(photonRays_);
        st.numbers["surface_map_photons_per_pass"] = passes_ ? double(storedSurface_) / passes_ : 0;
        st.numbers["volume_map_photons_per_pass"] = passes_ ? double(storedVolume_) / passes_ : 0;
        st.numbers["photon_trace_s"] = traceSeconds_;
        st.numbers["map_build_s"] = buildSeconds_;
        st.numbers["volume_map_build_s"] = volumeBuildSeconds_;
        st.numbers["map_queries"] = double(queries_.load());
        st.numbers["map_bytes"] = double(bytes_);
        st.numbers["k"] = k_;
        st.numbers["max_radius_m"] = maxRadius_;
        if (estimator_ == VolumeEstimator::March) st.numbers["step_m"] = step_;
        if (lights_) reportLightSampler(*lights_, st);
    }

    uint64_t memoryEstimate(const RenderContext& ctx) const override {
        const int maxK = std::max(ctx.maxBounces - 1, 0);
        const double perEmitted = storedPerEmittedBound(ctx.scene, maxK);
        // A volume photon path stores at most once per event: at most maxK + 1.
        const double vol = ctx.scene.features().media ? double(volumePhotons_) * (maxK + 1) : 0;
        return uint64_t((double(photons_) * perEmitted + vol) * kPhotonBytesEstimate);
    }

private:
    // Light sample at a medium point x: p(wo, wi) Le T / pdf (no MIS: the
    // camera path ends at x, the volume map supplies the rest).
    float singleScattering(const Scene& scene, Vec3 x, Vec3 wo, float g, float uL, Vec2 u, Rng& rng) const {
        const LightPoint lp = lights_->sampleLightPoint(x, Vec3{0, 0, 0}, uL, u);
        if (lp.pdfA <= 0) return 0;
        const Vec3 dv = lp.p - x;
        const float dist2 = lengthSquared(dv);
        const Vec3 wi = dv * (1 / std::sqrt(dist2));
        const float cosL = -dot(lp.ng, wi);
        if (cosL <= 0) return 0;
        const Vec3 target = offsetRayOrigin(lp.p, lp.ng, -wi);
        const Ray shadow{x, target - x, 1.0f - 1e-4f};
        if (scene.occluded(shadow)) return 0;
        const float T = transmittanceRatio(scene.media(), shadow.o, shadow.d, shadow.tMax, rng, majorant_);
        return phaseEval(g, wo, wi) * lp.Le * T * cosL / (lp.pdfA * dist2);
    }

    // Sum over the volume photons around x of p(wo, -w_p) dPhi_p / (4/3 pi r^3)
    // (Jensen and Christensen 1998, eq. 10), photons with at most maxBounces events.
    float volumeDensity(Vec3 x, Vec3 wo, float g, int maxBounces, std::vector<PhotonNeighbor>& nb) const {
        if (volume_.empty() || maxBounces < 1) return 0;
        volume_.knn(x, k_, maxRadius_ * maxRadius_, nb);
        size_t count = nb.size();
        float r2 = maxRadius_ * maxRadius_;
        if (int(count) == k_ && k_ > 1) r2 = nb.back().dist2, --count;  // the k-th defines r, left out
        if (!(r2 > 0)) return 0;
        const auto& ph = volume_.photons();
        float sum = 0;
        for (size_t i = 0; i < count; ++i) {
            const Photon& p = ph[nb[i].index];
            if (p.bounces <= maxBounces) sum += p.power * phaseEval(g, wo, -p.n);
        }
        return sum / (4.0f / 3.0f * kPi * r2 * std::sqrt(r2));
    }

    // Collision estimator at x (density T sigma_t): single + multiple scattering
    // divided by albedo (the caller multiplies).
    float inScattered(const RenderContext& ctx, const MediumInteraction& mi, Vec3 wo, int d, Sampler& sampler,
                      std::vector<PhotonNeighbor>& nb, uint64_t& queries) const {
        const float g = mi.medium->g();
        const float uL = sampler.get1D(dims::camera(d, dims::kLightChoice));
        const Vec2 u = sampler.get2D(dims::camera(d, dims::kLightPoint));
        float L = singleScattering(ctx.scene, mi.p, wo, g, uL, u, sampler.rng());
        const float sigmaT = mi.medium->sigmaT(mi.p);
        if (sigmaT > 0) {
            ++queries;
            L += volumeDensity(mi.p, wo, g, ctx.maxBounces - 1 - d, nb) / sigmaT;
        }
        return L;
    }

    // Ray marching over [0, tHit) of every medium the ray crosses; returns the
    // in-scattered radiance and the marched transmittance in *transmittance.
    // The jitter takes bounce d's roulette slot (vpm has no roulette); the light
    // samples of the unbounded number of steps come from the sampler's Rng.
    float march(const RenderContext& ctx, const Ray& ray, float tHit, int d, Sampler& sampler, std::vector<PhotonNeighbor>& nb,
                uint64_t& queries, float* transmittance) const {
        const Scene& scene = ctx.scene;
        const bool scatter = d < ctx.maxBounces;
        const float jitter = sampler.get1D(dims::camera(d, dims::kRoulette));
        Rng& rng = sampler.rng();
        float L = 0, T = 1;
        for (const Medium& m : scene.media()) {  // boxes do not overlap: their order does not matter for T
            float t0, t1;
            if (!m.clip(ray.o, ray.d, tHit, &t0, &t1)) continue;
            const int n = std::max(1, int(std::ceil((t1 - t0) / step_)));
            const float dt = (t1 - t0) / float(n);
            for (int i = 0; i < n && T > 1e-6f; ++i) {
                const Vec3 x = ray.o + ray.d * (t0 + (float(i) + jitter) * dt);
                const float sigmaT = m.sigmaT(x);
                if (sigmaT <= 0) continue;
                if (scatter) {
                    ++queries;
                    const float uL = rng.uniform(), u0 = rng.uniform(), u1 = rng.uniform();
                    const float S = sigmaT * singleScattering(scene, x, -ray.d, m.g(), uL, {u0, u1}, rng) +
                                    volumeDensity(x, -ray.d, m.g(), ctx.maxBounces - 1 - d, nb);
                    L += T * m.albedo() * S * dt;
                }
                T *= std::exp(-sigmaT * dt);
            }
        }
        *transmittance = T;
        return L;
    }

    // Direct light at a diffuse surface: a light sample and a cosine sample,
    // power heuristic, each with ratio-tracked transmittance (1 without media).
    float surfaceDirect(const Scene& scene, const SurfaceHit& hit, const Material& m, Vec3 wo, Sampler& sampler, int d) const {
        float L = 0;
        Rng& rng = sampler.rng();  // transmittance (unbounded)
        const float uL = sampler.get1D(dims::camera(d, dims::kLightChoice));
        const LightPoint lp = lights_->sampleLightPoint(hit.p, hit.ng, uL, sampler.get2D(dims::camera(d, dims::kLightPoint)));
        if (lp.pdfA > 0) {
            const Vec3 dv = lp.p - hit.p;
            const float dist2 = lengthSquared(dv);
            const Vec3 wi = dv * (1 / std::sqrt(dist2));
            const float cosL = -dot(lp.ng, wi);
            if (cosL > 0 && dot(hit.ng, wo) * dot(hit.ng, wi) > 0) {
                const Ray shadow = spawnRayTo(hit.p, hit.ng, lp.p, lp.ng);
                if (!scene.occluded(shadow)) {
                    const float T = media_ ? transmittanceRatio(scene.media(), shadow.o, shadow.d, shadow.tMax, rng, majorant_) : 1;
                    const float cosI = std::fabs(dot(hit.ng, wi));
                    const float pdfLightW = lp.pdfA * dist2 / cosL;
                    L += m.R * kInvPi * cosI * lp.Le * T * powerHeuristic(pdfLightW, cosI * kInvPi) / pdfLightW;
                }
            }
        }
        const auto bs = sampleDiffuse(m.R, hit.frame, wo, sampler.get2DPolar(dims::camera(d, dims::kDirection)));
        if (!bs) return L;
        const Ray ray = spawnRay(hit.p, hit.ng, bs->wi);
        const auto h = scene.intersect(ray);
        if (!h) return L;
        const float Le = emittedRadiance(scene.material(h->prim), h->ng, -ray.d);
        if (Le <= 0) return L;
        const float T = media_ ? transmittanceRatio(scene.media(), ray.o, ray.d, h->t, rng, majorant_) : 1;
        const float pdfLightW = lights_->pdfA(hit.p, hit.ng, h->prim) * h->t * h->t / dot(h->ng, -ray.d);
        return L + bs->weight * Le * T * powerHeuristic(bs->pdfW, pdfLightW);
    }

    int photons_, volumePhotons_, k_;
    float maxRadiusParam_, step_, maxRadius_ = 0.3f;
    VolumeEstimator estimator_ = VolumeEstimator::Collision;
    MajorantMode majorant_ = MajorantMode::Grid;
    LightSamplerKind lightKind_;
    std::unique_ptr<LightSampler> lights_;
    bool media_ = false, specular_ = true;
    int maxK_ = 0;
    PhotonMap surface_, volume_;
    int passes_ = 0;
    int64_t emitted_ = 0;
    uint64_t photonRays_ = 0, storedSurface_ = 0, storedVolume_ = 0, bytes_ = 0;
    double traceSeconds_ = 0, buildSeconds_ = 0, volumeBuildSeconds_ = 0;
    mutable std::atomic<uint64_t> queries_{0};
};

}  // namespace

std::vector<ParamSpec> volumetricPhotonMapperParams() {
    return {{"photons", "50000", "photons emitted per pass for the surface map"},
            {"volume_photons", "50000", "photons emitted per pass for the volume map (scenes with media)"},
            {"k", "50", "nearest photons per radiance estimate (surface and volume)"},
            {"max_radius", "0", "search radius cap in m (0: 0.1 x the smallest extent of the scene's bounds)"},
            {"estimator", "collision", "camera rays in media: collision (delta tracking) or march (ray marching)"},
            {"step", "0.05", "ray-marching step in m (estimator=march)"},
            {"majorant", "grid", "majorant for delta/ratio tracking: grid or global"},
            {"light_sampler", "spatial", "light selection for direct light and single scattering: spatial, tree, power or uniform (as pt)"}};
}

std::unique_ptr<Integrator> makeVolumetricPhotonMapper(const ParamMap& params) {
    return std::make_unique<VolumetricPhotonMapper>(params);
}

}  // namespace tb
