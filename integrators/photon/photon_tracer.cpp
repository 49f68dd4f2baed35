#include "integrators/photon/photon_tracer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/lights/emitted_ray.h"
#include "core/render/random_walk.h"
#include "core/scene/bsdf.h"
#include "core/scene/phase.h"

namespace tb {

namespace {

constexpr int64_t kChunk = 4096;  // photons per task; fixed, so the result does not depend on scheduling

// A photon's random numbers, from its Rng in sequence: emission (5), then per
// event the medium's (delta tracking, albedo, phase: PhotonVisitor::medium)
// and the surface's lobe, direction and roulette.
struct PhotonDraws {
    Rng& rng;
    float lobe(int) { return rng.uniform(); }
    Vec2 direction(int) {
        const float v0 = rng.uniform(), v1 = rng.uniform();
        return {v0, v1};
    }
    float roulette(int) { return rng.uniform(); }
};

// What the walk stores: the settings' surface rule and mark, volume photons
// at real collisions (media).
template <bool kSpecular>
struct PhotonVisitor {
    const Scene& scene;
    const PhotonTraceSettings& s;
    Rng& rng;
    std::vector<Photon>& surfaceOut;
    std::vector<Photon>& volumeOut;
    bool specularChain = true;

    MediumStep medium(Ray& ray, float tHit, int k, float power) {
        const auto mi = sampleCollision(scene.media(), ray, tHit, rng, s.majorant);
        if (!mi) return MediumStep::Passed;
        if (s.storeVolume && k >= 1) volumeOut.push_back(volumePhoton(mi->p, ray.d, power, k));
        if (k >= s.maxStoredBounces) return MediumStep::Ended;
        if (rng.uniform() >= mi->medium->albedo()) return MediumStep::Ended;  // absorbed
        const float v0 = rng.uniform(), v1 = rng.uniform();
        ray = {mi->p, samplePhase(mi->medium->g(), -ray.d, {v0, v1}).wi, INFINITY};
        specularChain = false;
        return MediumStep::Scattered;
    }

    bool surface(const SurfaceHit& hit, const Material& m, Vec3 wo, int k, float power) {
        if (!(kSpecular && m.isDelta())) {
            const bool store = s.surface == SurfaceStore::All || (s.surface == SurfaceStore::Caustic && k > 0 && specularChain);
            if (store) {
                const bool marked = s.mark == PhotonMark::Direct ? k == 0 : specularChain;
                surfaceOut.push_back(surfacePhoton(hit.p, hit.ng, wo, power, k, marked ? Photon::kSpecularPath : 0));
            }
            if (s.surface == SurfaceStore::Caustic) return false;  // the rest of this path is the global map's
            specularChain = false;
        }
        return k < s.maxStoredBounces;
    }
};

// kSpecular = false: the scene has no delta materials (Lambertian sampling
// only); kMedia = false: no delta tracking.
template <bool kSpecular, bool kMedia>
void tracePhoton(const RenderContext& ctx, const PhotonTraceSettings& s, int64_t i, std::vector<Photon>& surface,
                 std::vector<Photon>& volume) {
    const Scene& scene = ctx.scene;
    Rng rng(ctx.seed, s.stream, uint64_t(i));
    const float uL = rng.uniform(), u0 = rng.uniform(), u1 = rng.uniform();
    const float u2 = rng.uniform(), u3 = rng.uniform();
    const EmittedRay e = sampleEmittedRay(scene, s.emission, uL, {u0, u1}, {u2, u3});
    if (e.lp.pdfA <= 0 || e.cosTheta <= 0) return;  // (cosTheta > 0 always from an Rng: the light subpaths' rule)
    // Flux Le pi / pdfA per photon, over n photons.
    const float power = float(e.weight<double>() / double(s.count));
    PhotonDraws draws{rng};
    PhotonVisitor<kSpecular> visit{scene, s, rng, surface, volume};
    randomWalk<kSpecular, kMedia>(scene, spawnRay(e.lp.p, e.lp.ng, e.d), power, TransportMode::Importance,
                                  Roulette::ScatterWeight, draws, visit);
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
