#include "integrators/photon/photon_tracer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/scene/bsdf.h"
#include "core/scene/phase.h"

namespace tb {

namespace {

constexpr int64_t kChunk = 4096;  // photons per task; fixed, so the result does not depend on scheduling

Photon makePhoton(Vec3 p, Vec3 n, float power, int k, uint16_t flags) {
    Photon ph;
    ph.p = p;
    ph.n = n;
    ph.power = power;
    ph.bounces = uint16_t(k);
    ph.flags = flags;
    return ph;
}

// kSpecular = false: the scene has no delta materials (Lambertian sampling
// only); kMedia = false: no delta tracking.
template <bool kSpecular, bool kMedia>
void tracePhoton(const RenderContext& ctx, const PhotonTraceSettings& s, int64_t i, std::vector<Photon>& surface,
                 std::vector<Photon>& volume) {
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
    bool specularChain = true;
    for (int k = 0;; ++k) {
        const auto hit = scene.intersect(ray);
        if constexpr (kMedia) {
            const auto mi = sampleCollision(scene.media(), ray, hit ? hit->t : INFINITY, rng, s.majorant);
            if (mi) {
                if (s.storeVolume && k >= 1) volume.push_back(makePhoton(mi->p, ray.d, power, k, 0));
                if (k >= s.maxStoredBounces) return;
                if (rng.uniform() >= mi->medium->albedo()) return;  // absorbed
                const float v0 = rng.uniform(), v1 = rng.uniform();
                ray = {mi->p, samplePhase(mi->medium->g(), -ray.d, {v0, v1}).wi, INFINITY};
                specularChain = false;
                continue;
            }
        }
        if (!hit) return;
        const Material& m = scene.material(hit->prim);
        const Vec3 wo = -ray.d;
        const bool delta = kSpecular && m.isDelta();
        if (!delta) {
            const bool store = s.surface == SurfaceStore::All || (s.surface == SurfaceStore::Caustic && k > 0 && specularChain);
            if (store) {
                const bool marked = s.mark == PhotonMark::Direct ? k == 0 : specularChain;
                surface.push_back(makePhoton(hit->p, dot(hit->ng, wo) >= 0 ? hit->ng : -hit->ng, power, k,
                                             marked ? Photon::kSpecularPath : 0));
            }
            if (s.surface == SurfaceStore::Caustic) return;  // the rest of this path is the global map's
            specularChain = false;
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

using TraceFn = void (*)(const RenderContext&, const PhotonTraceSettings&, int64_t, std::vector<Photon>&,
                         std::vector<Photon>&);

TraceFn traceFunction(const PhotonTraceSettings& s) {
    if (s.media) return s.specular ? tracePhoton<true, true> : tracePhoton<false, true>;
    return s.specular ? tracePhoton<true, false> : tracePhoton<false, false>;
}

}  // namespace

PhotonTraceResult tracePhotons(const RenderContext& ctx, const PhotonTraceSettings& s) {
    PhotonTraceResult r;
    r.emitted = s.count;
    if (s.count <= 0 || ctx.scene.lightCount() == 0 || s.maxStoredBounces < 0) return r;
    const TraceFn trace = traceFunction(s);
    const int64_t chunks = (s.count + kChunk - 1) / kChunk;
    std::vector<std::vector<Photon>> surface(static_cast<size_t>(chunks)), volume(static_cast<size_t>(chunks));
    std::vector<uint64_t> rays(static_cast<size_t>(chunks), 0);
    tbb::parallel_for(tbb::blocked_range<int64_t>(0, chunks, 1), [&](const tbb::blocked_range<int64_t>& range) {
        for (int64_t c = range.begin(); c < range.end(); ++c) {
            const uint64_t before = threadCounters().rays;
            if (s.surface != SurfaceStore::None) surface[size_t(c)].reserve(size_t(kChunk) * 2);
            const int64_t end = std::min(s.count, (c + 1) * kChunk);
            for (int64_t i = c * kChunk; i < end; ++i) trace(ctx, s, i, surface[size_t(c)], volume[size_t(c)]);
            rays[size_t(c)] = threadCounters().rays - before;
        }
    });
    size_t nSurface = 0, nVolume = 0;
    for (size_t c = 0; c < size_t(chunks); ++c) nSurface += surface[c].size(), nVolume += volume[c].size();
    r.photons.reserve(nSurface);
    r.volume.reserve(nVolume);
    for (size_t c = 0; c < size_t(chunks); ++c) {
        r.photons.insert(r.photons.end(), surface[c].begin(), surface[c].end());
        r.volume.insert(r.volume.end(), volume[c].begin(), volume[c].end());
        r.rays += rays[c];
    }
    return r;
}

double storedPerEmittedBound(const Scene& scene, int maxStoredBounces) {
    float R = 0;
    for (int i = 0; i < scene.primitiveCount(); ++i) {
        const Material& m = scene.material(i);
        if (!m.isDelta()) R = std::max(R, m.R);
    }
    const double cap = double(maxStoredBounces + 1);
    return R >= 1 ? cap : std::min(cap, 1.0 / (1.0 - R));
}

}  // namespace tb
