#include "ppm.h"

#include <atomic>
#include <chrono>
#include <cmath>

#include "../core/bsdf.h"
#include "../core/photon_estimate.h"
#include "../core/specular_bounce.h"
#include "../core/photon_tracer.h"

namespace tb {

namespace {

using Clock = std::chrono::steady_clock;

class ProgressivePhotonMapper final : public Integrator {
public:
    explicit ProgressivePhotonMapper(const ParamMap& p)
        : photonsPerPass_(p.getInt("photons_per_pass")),
          alpha_(p.getFloat("alpha")),
          initialRadiusParam_(p.getFloat("initial_radius")),
          visualize_(p.getString("visualize") == "photons") {
        try {
            kernel_ = parsePhotonKernel(p.getString("kernel"));
            indexKind_ = parsePhotonIndexKind(p.getString("index"));
        } catch (const std::invalid_argument& e) {
            throw ParamError(std::string("ppm: ") + e.what());
        }
        if (photonsPerPass_ < 1) throw ParamError("ppm: photons_per_pass must be >= 1");
        if (!(alpha_ > 0 && alpha_ < 1)) throw ParamError("ppm: alpha must be in (0, 1)");
        if (!(initialRadiusParam_ >= 0)) throw ParamError("ppm: initial_radius must be >= 0");
        const std::string v = p.getString("visualize");
        if (v != "none" && v != "photons") throw ParamError("ppm: visualize '" + v + "' (valid: none, photons)");
        map_ = PhotonMap(indexKind_);
    }

    std::string name() const override { return "ppm"; }
    std::vector<std::string> extraLayers() const override {
        return visualize_ ? std::vector<std::string>{"photons"} : std::vector<std::string>{};
    }

    void prepare(const RenderContext& ctx) override {
        specular_ = ctx.scene.features().specular() || ctx.forced.specular;
        r1_ = initialRadiusParam_ > 0 ? initialRadiusParam_ : 0.02f * smallestExtent(ctx.scene);
    }

    std::string effects() const override {
        return std::string("photon-map=global(progressive) kernel=") + photonKernelName(kernel_) +
               " index=" + photonIndexName(indexKind_) + (specular_ ? " specular-paths" : " diffuse-only-paths");
    }

    // Knaus and Zwicker 2011, eq. 16: r_{i+1}^2 = r_i^2 (i + alpha) / (i + 1), i = 1, 2, ...
    static double radius2(double r1, double alpha, int pass) {
        double r2 = r1 * r1;
        for (int i = 1; i <= pass; ++i) r2 *= (i + alpha) / (i + 1);
        return r2;
    }

    void beginPass(const RenderContext& ctx, int pass) override {
        radius_ = float(std::sqrt(radius2(r1_, alpha_, pass)));
        PhotonTraceSettings s;
        s.specular = specular_;
        s.count = photonsPerPass_;
        s.stream = kPhotonStreamBase + uint64_t(pass);
        s.maxStoredBounces = ctx.maxBounces - 1;
        const auto t0 = Clock::now();
        PhotonTraceResult r = tracePhotons(ctx, s);
        traceSeconds_ += std::chrono::duration<double>(Clock::now() - t0).count();
        emitted_ += r.emitted, photonRays_ += r.rays, stored_ += r.photons.size();
        map_.build(std::move(r.photons));
        buildSeconds_ += map_.buildSeconds();
        bytes_ = std::max(bytes_, map_.bytes());
        ++passes_;
    }

    float sample(const RenderContext& ctx, int px, int py, Sampler& sampler, SampleSink& sink) const override {
        const Vec2 uf = sampler.get2D(dims::kFilm);
        Ray ray = ctx.camera.generateRay(float(px) + uf.x, float(py) + uf.y);
        const Scene& scene = ctx.scene;
        const int N = ctx.maxBounces;
        thread_local std::vector<PhotonNeighbor> scratch;
        float L = 0, beta = 1;
        for (int d = 0;; ++d) {
            const auto hit = scene.intersect(ray);
            if (!hit) break;
            const Material& m = scene.material(hit->prim);
            const Vec3 wo = -ray.d;
            L += beta * emittedRadiance(m, hit->ng, wo);  // only specular events so far
            if (d >= N) break;
            if (specular_ && m.isDelta()) {
                if (!followSpecularBounce(m, *hit, wo, sampler, d, beta, ray)) break;
                continue;
            }
            const Vec3 n = dot(hit->ng, wo) > 0 ? hit->ng : -hit->ng;
            const float E = photonDensityRadius(map_, {hit->p, n, N - 1 - d, false}, radius_, kernel_, scratch);
            queries_.fetch_add(1, std::memory_order_relaxed);
            L += beta * m.R * kInvPi * E;
            if (visualize_) sink.addPixel(1, E);
            break;
        }
        return L;
    }

    void reportStats(IntegratorStats& st) const override {
        st.text["maps"] = "global (one per pass, radius search)";
        st.text["radius_schedule"] = "r_{i+1}^2 = r_i^2 (i + alpha) / (i + 1) (Knaus and Zwicker 2011)";
        st.numbers["passes"] = passes_;
        st.numbers["alpha"] = alpha_;
        st.numbers["initial_radius_m"] = r1_;
        st.numbers["final_radius_m"] = radius_;
        st.numbers["photons_emitted"] = double(emitted_);
        st.numbers["photon_rays"] = double(photonRays_);
        st.numbers["map_photons_per_pass"] = passes_ ? double(stored_) / passes_ : 0;
        st.numbers["photon_trace_s"] = traceSeconds_;
        st.numbers["photons_per_s"] = traceSeconds_ > 0 ? double(emitted_) / traceSeconds_ : 0;
        st.numbers["map_build_s"] = buildSeconds_;
        st.numbers["map_queries"] = double(queries_.load());
        st.numbers["map_bytes"] = double(bytes_);
        st.numbers["bytes_per_photon"] = map_.size() ? double(map_.bytes()) / double(map_.size()) : 0;
        st.text["kernel"] = photonKernelName(kernel_);
        st.text["index"] = photonIndexName(indexKind_);
    }

    uint64_t memoryEstimate(const RenderContext& ctx) const override {
        const double perEmitted = storedPerEmittedBound(ctx.scene, std::max(ctx.maxBounces - 1, 0));
        return uint64_t(double(photonsPerPass_) * perEmitted * kPhotonBytesEstimate);
    }

private:
    int photonsPerPass_;
    float alpha_, initialRadiusParam_;
    bool visualize_;
    PhotonKernel kernel_ = PhotonKernel::Epanechnikov;
    PhotonIndexKind indexKind_ = PhotonIndexKind::Flann;
    bool specular_ = true;
    float r1_ = 0.06f, radius_ = 0.06f;
    PhotonMap map_;
    int passes_ = 0;
    int64_t emitted_ = 0;
    uint64_t photonRays_ = 0, stored_ = 0, bytes_ = 0;
    double traceSeconds_ = 0, buildSeconds_ = 0;
    mutable std::atomic<uint64_t> queries_{0};
};

}  // namespace

std::vector<ParamSpec> progressivePhotonMapperParams() {
    return {{"photons_per_pass", "50000", "photons traced (and a new FLANN tree built) per pass"},
            {"alpha", "0.6667", "radius reduction, r_{i+1}^2 = r_i^2 (i + alpha) / (i + 1); in (0, 1)"},
            {"initial_radius", "0", "r_1 in m (0: 0.02 x the smallest extent of the scene's bounds)"},
            {"kernel", "epanechnikov", "density kernel: box, cone or epanechnikov"},
            {"visualize", "none", "photons: also write NAME.photons.exr (photon flux density)"},
            {"index", "flann", "photon map k-d tree: flann or nanoflann"}};
}

std::unique_ptr<Integrator> makeProgressivePhotonMapper(const ParamMap& params) {
    return std::make_unique<ProgressivePhotonMapper>(params);
}

}  // namespace tb
