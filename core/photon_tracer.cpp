#include "photon_tracer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "bsdf.h"

namespace tb {

namespace {

constexpr int64_t kChunk = 4096;  // photons per task; fixed, so the result does not depend on scheduling

template <bool kSpecular>
void tracePhoton(const RenderContext& ctx, const PhotonTraceSettings& s, int64_t i, std::vector<Photon>& out) {
    const Scene& scene = ctx.scene;
    Rng rng(ctx.seed, s.stream, uint64_t(i));
    const float uL = rng.uniform(), u0 = rng.uniform(), u1 = rng.uniform();
    const float u2 = rng.uniform(), u3 = rng.uniform();
    const LightPoint lp = scene.sampleLightPoint(uL, {u0, u1});
    if (lp.pdfA <= 0) return;
    // Cosine emission: Le cos / (pdfA cos / pi) = Le pi / pdfA per photon, over n photons.
    float power = float(double(lp.Le) * kPi / lp.pdfA / double(s.count));
    const Vec3 d = Frame(lp.ng).toWorld(sampleCosineHemisphere({u2, u3}));
    Ray ray = spawnRay(lp.p, lp.ng, d);
    bool specularPath = true;
    for (int k = 0;; ++k) {
        const auto hit = scene.intersect(ray);
        if (!hit) return;
        const Material& m = scene.material(hit->prim);
        const Vec3 wo = -ray.d;
        const bool delta = kSpecular && m.isDelta();
        if (!delta) {
            if (!s.causticOnly || (k > 0 && specularPath)) {
                Photon ph;
                ph.p = hit->p;
                ph.n = dot(hit->ng, wo) >= 0 ? hit->ng : -hit->ng;
                ph.power = power;
                ph.bounces = uint16_t(k);
                ph.flags = specularPath ? Photon::kSpecularPath : 0;
                out.push_back(ph);
            }
            if (s.causticOnly) return;  // the rest of this path is the global map's
            specularPath = false;
        }
        if (k >= s.maxStoredBounces) return;
        const float uLobe = rng.uniform(), v0 = rng.uniform(), v1 = rng.uniform();
        const auto bs = kSpecular ? bsdfSample(m, hit->ng, wo, uLobe, {v0, v1}, TransportMode::Importance)
                                  : sampleDiffuse(m.R, hit->frame, wo, {v0, v1});
        if (!bs || bs->weight <= 0) return;
        // Russian roulette by the scattering weight (the reflectance for diffuse).
        const float q = std::min(1.0f, bs->weight);
        if (rng.uniform() >= q) return;
        power *= bs->weight / q;
        ray = spawnRay(hit->p, hit->ng, bs->wi);
    }
}

}  // namespace

PhotonTraceResult tracePhotons(const RenderContext& ctx, const PhotonTraceSettings& s) {
    PhotonTraceResult r;
    r.emitted = s.count;
    if (s.count <= 0 || ctx.scene.lightCount() == 0 || s.maxStoredBounces < 0) return r;
    const int64_t chunks = (s.count + kChunk - 1) / kChunk;
    std::vector<std::vector<Photon>> parts(static_cast<size_t>(chunks));
    std::vector<uint64_t> rays(static_cast<size_t>(chunks), 0);
    tbb::parallel_for(tbb::blocked_range<int64_t>(0, chunks, 1), [&](const tbb::blocked_range<int64_t>& range) {
        for (int64_t c = range.begin(); c < range.end(); ++c) {
            const uint64_t before = threadCounters().rays;
            auto& out = parts[size_t(c)];
            out.reserve(size_t(kChunk) * 2);
            const int64_t end = std::min(s.count, (c + 1) * kChunk);
            for (int64_t i = c * kChunk; i < end; ++i) {
                if (s.specular) tracePhoton<true>(ctx, s, i, out);
                else tracePhoton<false>(ctx, s, i, out);
            }
            rays[size_t(c)] = threadCounters().rays - before;
        }
    });
    size_t total = 0;
    for (const auto& p : parts) total += p.size();
    r.photons.reserve(total);
    for (size_t c = 0; c < parts.size(); ++c) {
        r.photons.insert(r.photons.end(), parts[c].begin(), parts[c].end());
        r.rays += rays[c];
    }
    return r;
}

}  // namespace tb
