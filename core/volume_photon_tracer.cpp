#include "volume_photon_tracer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "bsdf.h"
#include "phase.h"

namespace tb {

namespace {

constexpr int64_t kChunk = 4096;  // fixed: the result does not depend on scheduling

void tracePhoton(const RenderContext& ctx, const VolumePhotonTraceSettings& s, int64_t i, std::vector<Photon>& surf,
                 std::vector<Photon>& vol) {
    const Scene& scene = ctx.scene;
    Rng rng(ctx.seed, s.stream, uint64_t(i));
    const float uL = rng.uniform(), u0 = rng.uniform(), u1 = rng.uniform();
    const float u2 = rng.uniform(), u3 = rng.uniform();
    const LightPoint lp = scene.sampleLightPoint(uL, {u0, u1});
    if (lp.pdfA <= 0) return;
    float power = float(double(lp.Le) * kPi / lp.pdfA / double(s.count));
    const Vec3 d = Frame(lp.ng).toWorld(sampleCosineHemisphere({u2, u3}));
    Ray ray = spawnRay(lp.p, lp.ng, d);
    for (int k = 0;; ++k) {
        const auto hit = scene.intersect(ray);
        const auto mi = sampleCollision(scene.media(), ray, hit ? hit->t : INFINITY, rng, s.majorant);
        if (mi) {
            if (s.storeVolume && k >= 1) {
                Photon ph;
                ph.p = mi->p;
                ph.n = ray.d;
                ph.power = power;
                ph.bounces = uint16_t(k);
                vol.push_back(ph);
            }
            if (k >= s.maxStoredBounces) return;
            if (rng.uniform() >= mi->medium->albedo()) return;  // absorbed
            const float v0 = rng.uniform(), v1 = rng.uniform();
            ray = {mi->p, samplePhase(mi->medium->g(), -ray.d, {v0, v1}).wi, INFINITY};
            continue;
        }
        if (!hit) return;
        const Material& m = scene.material(hit->prim);
        const Vec3 wo = -ray.d;
        if (!m.isDelta() && s.storeSurface) {
            Photon ph;
            ph.p = hit->p;
            ph.n = dot(hit->ng, wo) >= 0 ? hit->ng : -hit->ng;
            ph.power = power;
            ph.bounces = uint16_t(k);
            ph.flags = k == 0 ? Photon::kSpecularPath : 0;  // direct: estimated by light sampling
            surf.push_back(ph);
        }
        if (k >= s.maxStoredBounces) return;
        const float uLobe = rng.uniform(), v0 = rng.uniform(), v1 = rng.uniform();
        const auto bs = bsdfSample(m, hit->ng, wo, uLobe, {v0, v1}, TransportMode::Importance);
        if (!bs || bs->weight <= 0) return;
        const float q = std::min(1.0f, bs->weight);
        if (rng.uniform() >= q) return;
        power *= bs->weight / q;
        ray = spawnRay(hit->p, hit->ng, bs->wi);
    }
}

}  // namespace

VolumePhotonTraceResult traceVolumePhotons(const RenderContext& ctx, const VolumePhotonTraceSettings& s) {
    VolumePhotonTraceResult r;
    r.emitted = s.count;
    if (s.count <= 0 || ctx.scene.lightCount() == 0 || s.maxStoredBounces < 0) return r;
    const int64_t chunks = (s.count + kChunk - 1) / kChunk;
    std::vector<std::vector<Photon>> surf(static_cast<size_t>(chunks)), vol(static_cast<size_t>(chunks));
    std::vector<uint64_t> rays(static_cast<size_t>(chunks), 0);
    tbb::parallel_for(tbb::blocked_range<int64_t>(0, chunks, 1), [&](const tbb::blocked_range<int64_t>& range) {
        for (int64_t c = range.begin(); c < range.end(); ++c) {
            const uint64_t before = threadCounters().rays;
            const int64_t end = std::min(s.count, (c + 1) * kChunk);
            for (int64_t i = c * kChunk; i < end; ++i) tracePhoton(ctx, s, i, surf[size_t(c)], vol[size_t(c)]);
            rays[size_t(c)] = threadCounters().rays - before;
        }
    });
    for (size_t c = 0; c < size_t(chunks); ++c) {
        r.surface.insert(r.surface.end(), surf[c].begin(), surf[c].end());
        r.volume.insert(r.volume.end(), vol[c].begin(), vol[c].end());
        r.rays += rays[c];
    }
    return r;
}

}  // namespace tb
