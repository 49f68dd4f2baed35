// Photon tracing (Jensen 2001, ch. 5): photons leave the luminaires chosen by
// power, at a uniform point, in a cosine-distributed direction, each carrying
// flux Phi = Le pi / pdfA / n (all equal: sum of stored first-hit flux is the
// total power sum pi A Le). At every non-delta hit the photon is stored; it
// then scatters by the BSDF (importance transport) and survives Russian
// roulette with probability min(1, weight), so its flux stays constant for
// reflectances <= 1.
//
// Determinism: photon i of a batch draws only from Rng(seed, stream, i) and the
// photons are stored in index order (chunks traced in parallel, concatenated in
// chunk order), so a map is bit-identical for any thread count. Streams of
// photon batches start at kPhotonStreamBase, far above any pixel index.
//
// --max-bounces: a photon stored after k scattering events may only be used by
// a camera path that adds at most N - k - 1 more (the event at the gather
// point and the camera's specular chain), so that whole paths have at most N
// events; the tracer stops a photon after `maxStoredBounces` events.
#pragma once

#include <cstdint>
#include <vector>

#include "integrator.h"
#include "photon_map.h"

namespace tb {

inline constexpr uint64_t kPhotonStreamBase = uint64_t(1) << 48;

struct PhotonTraceSettings {
    int64_t count = 0;          // photons emitted (paths)
    uint64_t stream = kPhotonStreamBase;
    int maxStoredBounces = 4;   // store photons with at most this many events before them
    bool specular = true;       // general material code (false: all-diffuse fast path)
    bool causticOnly = false;   // store only L S+ D photons (the caustic map), stop at the first diffuse event
};

struct PhotonTraceResult {
    std::vector<Photon> photons;  // in emission-index order
    int64_t emitted = 0;
    uint64_t rays = 0;
};

// Runs in the calling TBB arena (parallel over chunks of photons).
PhotonTraceResult tracePhotons(const RenderContext& ctx, const PhotonTraceSettings& s);

}  // namespace tb

namespace tb {

// The smallest side of the scene's bounding box (a room's height in the seed scenes).
inline float smallestExtent(const Scene& scene) {
    const Vec3 e = scene.boundsMax() - scene.boundsMin();
    return std::max(1e-3f, std::min(e.x, std::min(e.y, e.z)));
}

// Photons stored per emitted photon (global map), an upper bound in expectation
// for memory estimates: a path stores once per diffuse event, at most
// maxStoredBounces + 1 times, and survives a diffuse event with probability at
// most the largest diffuse reflectance R (delta events store nothing), so the
// count is at most min(maxStoredBounces + 1, 1 / (1 - R)). A caustic photon is
// stored at most once.
inline double storedPerEmittedBound(const Scene& scene, int maxStoredBounces) {
    float R = 0;
    for (int i = 0; i < scene.primitiveCount(); ++i) {
        const Material& m = scene.material(i);
        if (!m.isDelta()) R = std::max(R, m.R);
    }
    const double cap = double(maxStoredBounces + 1);
    return R >= 1 ? cap : std::min(cap, 1.0 / (1.0 - R));
}

// Bytes per stored photon for the estimate: the photon (32), the tree's
// reordered point (12), permutation (4) and nodes (~14 at leaf size 10):
// 61.9 measured for FLANN, 57.5 for nanoflann (testbed_bench), rounded up.
inline constexpr double kPhotonBytesEstimate = sizeof(Photon) + 32;

}  // namespace tb
