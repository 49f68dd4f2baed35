#include "integrators/photon/photon_mapper.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>

#include "core/lights/direct_light.h"
#include "core/lights/image_emission.h"
#include "core/lights/light_cache.h"
#include "core/scene/bsdf.h"
#include "core/scene/phase.h"
#include "integrators/photon/eye_walk.h"

namespace tb {

namespace {

using Clock = std::chrono::steady_clock;

// A fixed-radius global map read after the final-gather bounce uses twice the
// caustic map's radius: its blur is averaged over the gather's cosine lobe, as
// pm's k-nearest gathering reads its global map with wider discs than its
// caustic map (Jensen 2001, ch. 9), and a wider disc holds more photons.
constexpr float kGatherRadiusScale = 2;

double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// One map of the family: its photons per pass and what they have cost.
struct MapSlot {
    std::string name;
    PhotonMap map;
    uint64_t stored = 0;  // photons stored, all passes
};

class PhotonMapper final : public Integrator {
public:
    explicit PhotonMapper(PhotonMapperConfig c) : cfg_(std::move(c)) {
        if (cfg_.index == PhotonIndexKind::Grid && cfg_.radius == PhotonRadius::Knn)
            throw ParamError(cfg_.name + ": index=grid answers fixed-radius queries only; k-nearest estimates need flann or nanoflann");
        global_.name = cfg_.globalMapName, caustic_.name = "caustic", volume_.name = "volume";
        global_.map = PhotonMap(cfg_.index), caustic_.map = PhotonMap(cfg_.index), volume_.map = PhotonMap(cfg_.index);
    }

    std::string name() const override { return cfg_.name; }
    std::vector<std::string> extraLayers() const override {
        return cfg_.visualize ? std::vector<std::string>{"photons"} : std::vector<std::string>{};
    }

    void prepare(const RenderContext& ctx) override {
        const int N = ctx.maxBounces;
        specular_ = ctx.scene.features().specular() || ctx.forced.specular;
        media_ = cfg_.media && ctx.scene.features().media;
        causticMap_ = ctx.scene.features().specular() && cfg_.causticPhotons > 0;
        const float extent = smallestExtent(ctx.scene);
        maxRadius_ = cfg_.maxRadius > 0 ? cfg_.maxRadius : 0.1f * extent;
        r1_ = initialRadius(ctx.scene, cfg_.initialRadius);
        // Gathering reads the global map one event later than the first diffuse vertex.
        globalMaxK_ = N - (cfg_.gather ? 2 : 1);
        if (cfg_.nee) lights_ = std::make_unique<LightSampler>(ctx.scene, cfg_.lightSampler);
        emission_ = std::make_unique<EmissionDistribution>(ctx.scene);
        multipleLights_ = ctx.scene.lightCount() > 1;
        if (cfg_.radius == PhotonRadius::Pixel) {
            const size_t n = size_t(ctx.camera.width()) * size_t(ctx.camera.height());
            pixelR2_.assign(n, r1_ * r1_);
            pixelN_.assign(n, 0.0);
            pixelFound_.assign(n, 0.0);
        }
    }

    // radius=pixel: one slot per pixel, the photons its visible point found.
    size_t statSlots(const RenderContext&) const override { return pixelR2_.size(); }

    void endPass(const RenderContext&, const std::vector<double>& found, int64_t) override {
        for (size_t i = 0; i < pixelR2_.size(); ++i) {
            const double M = found[i] - pixelFound_[i];  // this pass's (the sums run over all passes)
            pixelFound_[i] = found[i];
            if (M <= 0) continue;
            const double N = pixelN_[i], Nn = N + cfg_.alpha * M;
            pixelR2_[i] = float(double(pixelR2_[i]) * Nn / (N + M));
            pixelN_[i] = Nn;
        }
    }

    std::string effects() const override {
        std::string e = "photon-maps=" + cfg_.globalMapName + (causticMap_ ? "+caustic" : "") + (media_ ? "+volume" : "");
        e += cfg_.radius == PhotonRadius::Knn ? " radius=knn" : cfg_.radius == PhotonRadius::Pixel ? " radius=pixel" : " radius=shrinking";
        e += std::string(" kernel=") + photonKernelName(cfg_.kernel) + " index=" + photonIndexName(cfg_.index);
        if (cfg_.nee) e += cfg_.media ? " nee+cosine-mis" : " nee";
        if (cfg_.gather) e += " final-gather";
        else if (cfg_.readGlobal) e += " " + cfg_.globalMapName + "-map-direct";
        if (media_) {
            e += std::string(" volume-estimator=") + volumeEstimatorName(cfg_.estimator);
            if (cfg_.estimator == VolumeEstimator::March) e += " step=" + std::to_string(cfg_.step);
            e += std::string(" majorant=") + (cfg_.majorant == MajorantMode::Grid ? "grid" : "global");
        }
        e += specular_ ? " specular-paths" : " diffuse-only-paths";
        if (lights_) e += lights_->effect();
        if (multipleLights_) e += std::string(" light-paths(") + emissionName(cfg_.lightPaths) + ")";
        return e;
    }

    void beginPass(const RenderContext& ctx, int pass) override {
        const int N = ctx.maxBounces;
        // The emission estimate runs inside the first pass, so its time counts.
        // Its camera paths choose lights as the photon mapper's light sampling
        // does, and count the light the photons carry: beyond the visible point
        // where light sampling takes the direct light there, all of it where it
        // does not (ppm estimate=photons: by the tree).
        if (pass == 0 && cfg_.lightPaths == EmissionKind::Image && multipleLights_) {
            std::unique_ptr<LightSampler> tree;
            if (!lights_) tree = std::make_unique<LightSampler>(ctx.scene, LightSamplerKind::Tree);
            emission_ = imageDrivenEmission(ctx, lights_ ? *lights_ : *tree, kEmissionPaths, kEmissionPowerFloor,
                                            cfg_.nee ? ImageTarget::IndirectLight : ImageTarget::AllLight);
        }
        if (cfg_.radius == PhotonRadius::Shrinking) {
            radius_ = float(std::sqrt(shrunkRadius2(r1_, cfg_.alpha, pass)));
            // A 3-D kernel: r^3 shrinks by the factor prod (i + alpha) / (i + 1).
            volumeRadius_ = float(r1_ * std::cbrt(shrunkRadius2(1, cfg_.alpha, pass)));
        }
        if (cfg_.radius == PhotonRadius::Pixel)  // the largest query of this pass (the grid's cell)
            radius_ = std::sqrt(*std::max_element(pixelR2_.begin(), pixelR2_.end()));
        const uint64_t stream = kPhotonStreamBase + uint64_t(cfg_.streamsPerPass) * uint64_t(pass);
        PhotonTraceSettings s;
        // The media tracer takes the general material path on every scene.
        s.specular = specular_ || cfg_.media;
        s.media = cfg_.media;
        s.majorant = cfg_.majorant;
        s.mark = cfg_.mark;
        s.emission = emission_->kind() == EmissionKind::Power ? nullptr : emission_.get();
        s.count = globalMaxK_ >= 0 ? cfg_.photons : 0;
        s.stream = stream;
        s.maxStoredBounces = globalMaxK_;
        trace(ctx, s, global_, false);
        if (causticMap_ && N - 1 >= 1) {
            s.count = cfg_.causticPhotons;
            s.stream = stream + 1;
            s.maxStoredBounces = N - 1;
            s.surface = SurfaceStore::Caustic;
            trace(ctx, s, caustic_, false);
        }
        if (media_) {
            s.count = N - 1 >= 1 ? cfg_.volumePhotons : 0;
            s.stream = stream + 1;
            s.maxStoredBounces = N - 1;
            s.surface = SurfaceStore::None;
            s.storeVolume = true;
            trace(ctx, s, volume_, true);
        }
        ++passes_;
        bytes_ = std::max(bytes_, global_.map.bytes() + caustic_.map.bytes() + volume_.map.bytes());
    }

    float sample(const RenderContext& ctx, int px, int py, Sampler& sampler, SampleSink& sink) const override {
        const Vec2 uf = sampler.get2D(dims::kFilm);
        const Ray ray = ctx.camera.generateRay(float(px) + uf.x, float(py) + uf.y);
        thread_local std::vector<PhotonNeighbor> scratch;
        uint64_t queries = 0;
        const auto t0 = Clock::now();
        auto segment = [&](const Ray& r, const std::optional<SurfaceHit>& hit, int d, float& beta, float& L) {
            return !media_ || mediumSegment(ctx, r, hit ? hit->t : INFINITY, d, sampler, beta, L, scratch, queries);
        };
        const int pixel = py * ctx.camera.width() + px;
        auto atDiffuse = [&](const SurfaceHit& hit, const Material& m, Vec3 wo, int d, float beta, float& L) {
            diffuseVertex(ctx, hit, m, wo, d, sampler, sink, beta, L, scratch, queries, pixel);
        };
        const float L = eyeWalk(ctx, ray, sampler, segment, atDiffuse);
        if (queries) queries_ += queries;
        sampleNanos_ += uint64_t(std::chrono::duration<double, std::nano>(Clock::now() - t0).count());
        return L;
    }

    void reportStats(IntegratorStats& st) const override {
        std::string maps = cfg_.globalMapName;
        if (causticMap_) maps += "+caustic";
        if (media_) maps += "+volume";
        if (cfg_.causticPhotons > 0 && !causticMap_) maps += " (no caustic map: no mirrors or glass)";
        if (cfg_.media && !media_) maps += " (no volume map: no medium)";
        st.text["maps"] = maps;
        st.numbers["passes"] = double(passes_);
        st.numbers["photons_emitted"] = double(emitted_);
        st.numbers["photon_rays"] = double(photonRays_);
        size_t held = 0;
        uint64_t heldBytes = 0;
        for (const MapSlot* m : {&global_, &caustic_, &volume_}) {
            if (m != &global_ && !(m == &caustic_ ? causticMap_ : media_)) continue;
            st.numbers[m->name + "_map_photons_per_pass"] = passes_ ? double(m->stored) / passes_ : 0;
            held += m->map.size(), heldBytes += m->map.bytes();
        }
        st.numbers["photon_trace_s"] = traceSeconds_;
        st.numbers["photons_per_s"] = traceSeconds_ > 0 ? double(emitted_) / traceSeconds_ : 0;
        st.numbers["map_build_s"] = buildSeconds_;
        if (media_) st.numbers["volume_map_build_s"] = volumeBuildSeconds_;
        st.numbers["map_queries"] = double(queries_.load());
        st.numbers["camera_sample_s_cpu"] = double(sampleNanos_.load()) * 1e-9;
        st.numbers["map_bytes"] = double(bytes_);
        st.numbers["bytes_per_photon"] = held > 0 ? double(heldBytes) / double(held) : 0;
        if (cfg_.radius == PhotonRadius::Knn) {
            st.numbers["k"] = cfg_.k;
            st.numbers["max_radius_m"] = maxRadius_;
        } else if (cfg_.radius == PhotonRadius::Pixel) {
            st.text["radius_schedule"] =
                "per pixel, N += alpha M, r^2 *= (N + alpha M) / (N + M) (Hachisuka and Jensen 2009), passes averaged";
            st.numbers["alpha"] = cfg_.alpha;
            st.numbers["initial_radius_m"] = r1_;
            std::vector<float> r2 = pixelR2_;
            if (!r2.empty()) {
                std::sort(r2.begin(), r2.end());
                st.numbers["final_radius_m_min"] = std::sqrt(r2.front());
                st.numbers["final_radius_m_median"] = std::sqrt(r2[r2.size() / 2]);
                st.numbers["final_radius_m_max"] = std::sqrt(r2.back());
            }
        } else {
            st.text["radius_schedule"] = "r_{i+1}^2 = r_i^2 (i + alpha) / (i + 1) (Knaus and Zwicker 2011)";
            st.numbers["alpha"] = cfg_.alpha;
            st.numbers["initial_radius_m"] = r1_;
            st.numbers["final_radius_m"] = radius_;
            if (media_ && cfg_.estimator == VolumeEstimator::Beam) {
                st.text["volume_radius_schedule"] = "the beam's radius is the surfaces' (its kernel is 2-D across the ray)";
            } else if (media_) {
                st.text["volume_radius_schedule"] = "r_{i+1}^3 = r_i^3 (i + alpha) / (i + 1)";
                st.numbers["final_volume_radius_m"] = volumeRadius_;
            }
        }
        st.text["kernel"] = photonKernelName(cfg_.kernel);
        st.text["index"] = photonIndexName(cfg_.index);
        if (media_) {
            st.text["estimator"] = volumeEstimatorName(cfg_.estimator);
            st.text["majorant"] = cfg_.majorant == MajorantMode::Grid ? "grid" : "global";
            if (cfg_.estimator == VolumeEstimator::March) st.numbers["step_m"] = cfg_.step;
        }
        if (lights_) reportLightSampler(*lights_, st);
        if (emission_ && multipleLights_) reportLightPaths(*emission_, st);
    }

    uint64_t memoryEstimate(const RenderContext& ctx) const override {
        const int maxK = std::max(ctx.maxBounces - 1, 0);
        const double perEmitted = storedPerEmittedBound(ctx.scene, maxK);
        // A caustic photon is stored once; a volume photon path at most once per event.
        const double caustic = ctx.scene.features().specular() ? double(cfg_.causticPhotons) : 0;
        const double volume = cfg_.media && ctx.scene.features().media ? double(cfg_.volumePhotons) * (maxK + 1) : 0;
        const double pixels = cfg_.radius == PhotonRadius::Pixel ? double(ctx.camera.width()) * ctx.camera.height() : 0;
        return uint64_t((double(cfg_.photons) * perEmitted + caustic + volume) * kPhotonBytesEstimate + pixels * 20);
    }

private:
    // Knaus and Zwicker 2011, eq. 16: r_{i+1}^2 = r_i^2 (i + alpha) / (i + 1), i = 1, 2, ...
    static double shrunkRadius2(double r1, double alpha, int pass) {
        double r2 = r1 * r1;
        for (int i = 1; i <= pass; ++i) r2 *= (i + alpha) / (i + 1);
        return r2;
    }

    void trace(const RenderContext& ctx, const PhotonTraceSettings& s, MapSlot& slot, bool volume) {
        const auto t0 = Clock::now();
        PhotonTraceResult r = tracePhotons(ctx, s);
        traceSeconds_ += secondsSince(t0);
        emitted_ += r.emitted, photonRays_ += r.rays;
        std::vector<Photon>& photons = volume ? r.volume : r.photons;
        slot.stored += photons.size();
        // The grid's largest query: a beam asks for balls a little wider than its radius.
        const float surface = &slot == &global_ && cfg_.gather ? kGatherRadiusScale * radius_ : radius_;
        const float largest = !volume ? surface : cfg_.estimator == VolumeEstimator::Beam ? kBeamQueryRadiusFactor * radius_ : volumeRadius_;
        slot.map.build(std::move(photons), largest);
        buildSeconds_ += slot.map.buildSeconds();
        if (volume) volumeBuildSeconds_ += slot.map.buildSeconds();
    }

    // The flux density of `map` at a surface query, by the configured radius
    // rule (radius=pixel: the radius of `pixel`; nb holds the photons within it).
    // `gathered`: the global map read where the gather ray lands, at
    // kGatherRadiusScale times the radius.
    float density(const PhotonMap& map, const PhotonQuery& q, std::vector<PhotonNeighbor>& nb, uint64_t& queries,
                  int pixel, bool gathered = false) const {
        ++queries;
        if (cfg_.radius == PhotonRadius::Pixel) return photonDensityRadius(map, q, std::sqrt(pixelR2_[size_t(pixel)]), cfg_.kernel, nb);
        if (cfg_.radius == PhotonRadius::Shrinking)
            return photonDensityRadius(map, q, gathered ? kGatherRadiusScale * radius_ : radius_, cfg_.kernel, nb);
        return photonDensityKnn(map, q, cfg_.k, maxRadius_, cfg_.kernel, nb);
    }

    // The volume map's in-scattered flux density at x toward wo, by the radius rule.
    float volumeDensity(Vec3 x, Vec3 wo, float g, int maxBounces, std::vector<PhotonNeighbor>& nb) const {
        if (cfg_.radius == PhotonRadius::Shrinking) return volumeDensityRadius(volume_.map, x, wo, g, maxBounces, volumeRadius_, nb);
        return volumeDensityKnn(volume_.map, x, wo, g, maxBounces, cfg_.k, maxRadius_, nb);
    }

    // The estimate at the first diffuse vertex (event d), in the order of the header.
    void diffuseVertex(const RenderContext& ctx, const SurfaceHit& hit, const Material& m, Vec3 wo, int d, Sampler& sampler,
                       SampleSink& sink, float beta, float& L, std::vector<PhotonNeighbor>& nb, uint64_t& queries,
                       int pixel) const {
        const int N = ctx.maxBounces;
        const Vec3 n = dot(hit.ng, wo) > 0 ? hit.ng : -hit.ng;
        const PhotonQuery all{hit.p, n, N - 1 - d, false}, unmarked{hit.p, n, N - 1 - d, true};
        if (cfg_.nee) L += beta * (cfg_.media ? directWithCosine(ctx, hit, m, wo, d, sampler) : directLight(ctx, hit, m, wo, d, sampler));
        if (causticMap_) L += beta * m.R * kInvPi * density(caustic_.map, all, nb, queries, pixel);
        float E = 0;
        if (cfg_.visualize) sink.addPixel(1, E = density(global_.map, all, nb, queries, pixel));
        if (cfg_.readGlobal && !cfg_.gather) {
            // Marked photons are light that light sampling (and the caustic map) estimate.
            const PhotonQuery& q = cfg_.nee ? unmarked : all;
            if (!cfg_.visualize || cfg_.nee) E = density(global_.map, q, nb, queries, pixel);  // else E and nb are the visualized `all`
            if (!pixelR2_.empty()) sink.stat(uint32_t(pixel), float(photonsAccepted(global_.map, q, nb)));
            L += beta * m.R * kInvPi * E;
        }
        if (cfg_.cosineBounce) L += beta * m.R * cosineBounce(ctx, hit, wo, d, sampler, nb, queries);
    }

    // Light sampling at a Lambertian vertex (its cosine-sample half is the cosine bounce).
    float directLight(const RenderContext& ctx, const SurfaceHit& hit, const Material& m, Vec3 wo, int d, Sampler& sampler) const {
        const float uL = sampler.get1D(dims::camera(d, dims::kLightChoice));
        const Vec2 u = sampler.get2D(dims::camera(d, dims::kLightPoint));
        return sampleLd<false, false>(ctx.scene, *lights_, hit, m, wo, uL, u);
    }

    // Direct light where media may lie between: a light sample and a cosine
    // sample, power heuristic, each with ratio-tracked transmittance (1 without media).
    float directWithCosine(const RenderContext& ctx, const SurfaceHit& hit, const Material& m, Vec3 wo, int d,
                           Sampler& sampler) const {
        const Scene& scene = ctx.scene;
        Rng& rng = sampler.rng();  // transmittance (unbounded)
        const float uL = sampler.get1D(dims::camera(d, dims::kLightChoice));
        const Vec2 u = sampler.get2D(dims::camera(d, dims::kLightPoint));
        const float L = media_ ? sampleLd<false, true>(scene, *lights_, hit, m, wo, uL, u, &rng, cfg_.majorant)
                               : sampleLd<false, false>(scene, *lights_, hit, m, wo, uL, u);
        const auto bs = sampleDiffuse(m.R, hit.frame, wo, sampler.get2DPolar(dims::camera(d, dims::kDirection)));
        if (!bs) return L;
        const Ray ray = spawnRay(hit.p, hit.ng, bs->wi);
        const auto h = scene.intersect(ray);
        if (!h) return L;
        const float Le = emittedRadiance(scene.material(h->prim), h->ng, -ray.d);
        if (Le <= 0) return L;
        const float T = media_ ? transmittanceRatio(scene.media(), ray.o, ray.d, h->t, rng, cfg_.majorant) : 1;
        return L + bs->weight * Le * T * scatterWeight(*lights_, hit.p, hit.ng, *h, -ray.d, bs->pdfW);
    }

    // One cosine bounce from the first diffuse vertex (event d): the luminaire it
    // hits directly (MIS with light sampling) and, with final gathering, the
    // global map's estimate at the diffuse vertex it reaches through specular
    // chains. Returns the incident-radiance estimate divided by R (the caller's
    // f cos / pdf = R).
    float cosineBounce(const RenderContext& ctx, const SurfaceHit& hit, Vec3 wo, int d, Sampler& sampler,
                       std::vector<PhotonNeighbor>& nb, uint64_t& queries) const {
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
            if (d2 == d + 1) {
                const float Le = emittedRadiance(m, h->ng, w);
                if (Le > 0) Li += Le * scatterWeight(*lights_, hit.p, hit.ng, *h, w, bs->pdfW);
            }
            if (!cfg_.gather || d2 >= N) break;
            if (m.isDelta()) {
                if (!followSpecularBounce(m, *h, w, sampler, d2, beta, ray)) break;
                continue;
            }
            const Vec3 n = dot(h->ng, w) > 0 ? h->ng : -h->ng;
            // (Gathering is pm's, whose radius rule is kNN: no pixel radius here.)
            Li += beta * m.R * kInvPi * density(global_.map, {h->p, n, N - 1 - d2, false}, nb, queries, -1, true);
            break;
        }
        return Li;
    }

    // A camera segment through media before `tHit` (event d): false where the
    // path ends in the medium (collision estimator), else the march's
    // in-scattering added and beta attenuated.
    bool mediumSegment(const RenderContext& ctx, const Ray& ray, float tHit, int d, Sampler& sampler, float& beta, float& L,
                       std::vector<PhotonNeighbor>& nb, uint64_t& queries) const {
        if (cfg_.estimator != VolumeEstimator::March) {
            const bool beam = cfg_.estimator == VolumeEstimator::Beam;
            if (beam && d < ctx.maxBounces) L += beta * beamEstimate(ctx, ray, tHit, d, sampler, nb, queries);
            const auto mi = sampleCollision(ctx.scene.media(), ray, tHit, sampler.rng(), cfg_.majorant);
            if (!mi) return true;
            if (d < ctx.maxBounces)
                L += beta * mi->medium->albedo() * inScattered(ctx, *mi, -ray.d, d, sampler, nb, queries, !beam);
            return false;
        }
        float T = 1;
        L += beta * march(ctx, ray, tHit, d, sampler, nb, queries, &T);
        beta *= T;
        return d < ctx.maxBounces;
    }

    // Collision estimator at x (density T sigma_t): single + multiple scattering
    // (the latter from the volume map where `multiple`) divided by albedo (the
    // caller multiplies).
    float inScattered(const RenderContext& ctx, const MediumInteraction& mi, Vec3 wo, int d, Sampler& sampler,
                      std::vector<PhotonNeighbor>& nb, uint64_t& queries, bool multiple) const {
        const float g = mi.medium->g();
        const float uL = sampler.get1D(dims::camera(d, dims::kLightChoice));
        const Vec2 u = sampler.get2D(dims::camera(d, dims::kLightPoint));
        float L = sampleLdMedium<false>(ctx.scene, *lights_, mi.p, wo, g, uL, u, sampler.rng(), cfg_.majorant);
        const float sigmaT = mi.medium->sigmaT(mi.p);
        if (multiple && sigmaT > 0) {
            ++queries;
            L += volumeDensity(mi.p, wo, g, ctx.maxBounces - 1 - d, nb) / sigmaT;
        }
        return L;
    }

    // The beam estimate of multiple scattering along [0, tHit) (event d): over
    // the photons beamPhotons finds in each medium the ray crosses,
    //   L = sum_p albedo T(t_p) p(wo, -w_p) Phi_p K(d_p)   (density.h's K),
    // T(t_p) by ratio tracking from the ray's origin, one unbiased estimate per
    // interval between consecutive photons (their product is unbiased for the
    // product of the intervals' transmittances).
    float beamEstimate(const RenderContext& ctx, const Ray& ray, float tHit, int d, Sampler& sampler,
                       std::vector<PhotonNeighbor>& nb, uint64_t& queries) const {
        const int maxBounces = ctx.maxBounces - 1 - d;
        if (maxBounces < 1) return 0;
        // One run of photons per medium box the ray crosses; the boxes do not
        // overlap, so ordering the runs by where they start orders all the
        // photons by t (each run is sorted by beamPhotons).
        struct Run {
            float t0;
            size_t begin, end;
            const Medium* medium;
        };
        thread_local std::vector<BeamPhoton> hits, part;
        thread_local std::vector<Run> runs;
        hits.clear(), runs.clear();
        for (const Medium& m : ctx.scene.media()) {
            float t0, t1;
            if (!m.clip(ray.o, ray.d, tHit, &t0, &t1)) continue;
            ++queries;
            beamPhotons(volume_.map, ray.o, ray.d, t0, t1, radius_, maxBounces, nb, part);
            runs.push_back({t0, hits.size(), hits.size() + part.size(), &m});
            hits.insert(hits.end(), part.begin(), part.end());
        }
        std::sort(runs.begin(), runs.end(), [](const Run& a, const Run& b) { return a.t0 < b.t0; });
        const auto& ph = volume_.map.photons();
        float sum = 0, T = 1, tPrev = 0;
        for (const Run& run : runs)
            for (size_t i = run.begin; i < run.end && T > 0; ++i) {
                const BeamPhoton& h = hits[i];
                if (h.t > tPrev)
                    T *= transmittanceRatio(ctx.scene.media(), ray.o + ray.d * tPrev, ray.d, h.t - tPrev, sampler.rng(), cfg_.majorant);
                tPrev = std::max(tPrev, h.t);
                if (T <= 0) break;
                const Photon& p = ph[h.index];
                sum += run.medium->albedo() * T * p.power * phaseEval(run.medium->g(), -ray.d, -p.n) * beamKernel(h.d2, radius_);
            }
        return sum;
    }

    // Ray marching over [0, tHit) of every medium the ray crosses (Jensen 2001,
    // sec. 10.4): L += T albedo (sigma_t single + volume density) step,
    // T *= exp(-sigma_t step). The jitter takes bounce d's roulette slot (no
    // roulette here); the light samples of the unbounded number of steps come
    // from the sampler's Rng.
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
            const int n = std::max(1, int(std::ceil((t1 - t0) / cfg_.step)));
            const float dt = (t1 - t0) / float(n);
            for (int i = 0; i < n && T > 1e-6f; ++i) {
                const Vec3 x = ray.o + ray.d * (t0 + (float(i) + jitter) * dt);
                const float sigmaT = m.sigmaT(x);
                if (sigmaT <= 0) continue;
                if (scatter) {
                    ++queries;
                    const float uL = rng.uniform(), u0 = rng.uniform(), u1 = rng.uniform();
                    const float S =
                        sigmaT * sampleLdMedium<false>(scene, *lights_, x, -ray.d, m.g(), uL, {u0, u1}, rng, cfg_.majorant) +
                        volumeDensity(x, -ray.d, m.g(), ctx.maxBounces - 1 - d, nb);
                    L += T * m.albedo() * S * dt;
                }
                T *= std::exp(-sigmaT * dt);
            }
        }
        *transmittance = T;
        return L;
    }

    // The image-driven emission's camera paths and power floor (bdpt's).
    static constexpr int kEmissionPaths = 16384;
    static constexpr float kEmissionPowerFloor = 0.1f;

    PhotonMapperConfig cfg_;
    std::unique_ptr<LightSampler> lights_;
    std::unique_ptr<EmissionDistribution> emission_;
    bool specular_ = true, media_ = false, causticMap_ = false, multipleLights_ = false;
    float maxRadius_ = 0, r1_ = 0;  // set in prepare
    // Fixed-radius rules set these per pass; for k-nearest maps 0.06 m stays the
    // grid layout's cell that orders their photons (PhotonMap::build), and so their bits.
    float radius_ = 0.06f, volumeRadius_ = 0.06f;
    int globalMaxK_ = 0;
    // radius=pixel: r^2, N and the running sum of photons found, per pixel.
    std::vector<float> pixelR2_;
    std::vector<double> pixelN_, pixelFound_;
    MapSlot global_, caustic_, volume_;
    int passes_ = 0;
    int64_t emitted_ = 0;
    uint64_t photonRays_ = 0, bytes_ = 0;
    double traceSeconds_ = 0, buildSeconds_ = 0, volumeBuildSeconds_ = 0;
    mutable std::atomic<uint64_t> queries_{0}, sampleNanos_{0};
};

}  // namespace

std::unique_ptr<Integrator> makePhotonMapper(PhotonMapperConfig config) {
    return std::make_unique<PhotonMapper>(std::move(config));
}

const char* volumeEstimatorName(VolumeEstimator e) {
    return e == VolumeEstimator::Collision ? "collision" : e == VolumeEstimator::March ? "march" : "beam";
}

ParamSpec photonKernelParam() { return {"kernel", "epanechnikov", "density kernel: box, cone or epanechnikov"}; }
ParamSpec photonIndexParam(const char* defaultValue) {
    return {"index", defaultValue, "range search: flann or nanoflann (k-d trees), or grid (hashed grid, fixed radius: ppm)"};
}
ParamSpec photonVisualizeParam() {
    return {"visualize", "none", "photons: also write NAME.photons.exr (photon flux density)"};
}
ParamSpec photonAlphaParam() {
    return {"alpha", "0.6667", "shrinking radius: per pass r^2 (surfaces) and r^3 (volumes) scale by (i + alpha) / (i + 1); in (0, 1)"};
}
ParamSpec photonInitialRadiusParam() {
    return {"initial_radius", "0", "shrinking radius: r_1 in m (0: 0.02 x the smallest extent of the scene's bounds)"};
}
ParamSpec photonMaxRadiusParam() {
    return {"max_radius", "0", "search radius cap in m (0: 0.1 x the smallest extent of the scene's bounds)"};
}

void readPhotonCommonParams(const ParamMap& p, PhotonMapperConfig& c) {
    const auto& v = p.values();
    if (v.count("k")) {
        c.k = p.getInt("k");
        if (c.k < 1) throw ParamError(c.name + ": k must be >= 1");
    }
    if (v.count("max_radius")) {
        c.maxRadius = p.getFloat("max_radius");
        if (!(c.maxRadius >= 0)) throw ParamError(c.name + ": max_radius must be >= 0");
    }
    if (v.count("alpha")) {
        c.alpha = p.getFloat("alpha");
        if (!(c.alpha > 0 && c.alpha < 1)) throw ParamError(c.name + ": alpha must be in (0, 1)");
    }
    if (v.count("initial_radius")) {
        c.initialRadius = p.getFloat("initial_radius");
        if (!(c.initialRadius >= 0)) throw ParamError(c.name + ": initial_radius must be >= 0");
    }
    if (v.count("light_sampler")) c.lightSampler = lightSamplerFrom(p);
    if (v.count("light_paths")) c.lightPaths = lightPathsFrom(p);
    try {
        if (v.count("kernel")) c.kernel = parsePhotonKernel(p.getString("kernel"));
        if (v.count("index")) c.index = parsePhotonIndexKind(p.getString("index"));
    } catch (const std::invalid_argument& e) {
        throw ParamError(c.name + ": " + e.what());
    }
    if (v.count("visualize")) {
        const std::string s = p.getString("visualize");
        if (s != "none" && s != "photons") throw ParamError(c.name + ": visualize '" + s + "' (valid: none, photons)");
        c.visualize = s == "photons";
    }
}

}  // namespace tb
