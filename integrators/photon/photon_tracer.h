// Photon tracing (Jensen 2001, ch. 5; through media, Jensen and Christensen
// 1998): photons leave the luminaires chosen by power or by an
// EmissionDistribution (core/lights/emission.h: light_paths=image), at a
// uniform point, in a cosine-distributed direction, each carrying flux
// Phi = Le pi / pdfA / n with pdfA the choice's (by power all equal, and the
// stored first-hit flux sums to the total power sum pi A Le; by image its
// expectation does).
//   - At a non-delta surface a photon is stored in the surface map (by the
//     settings' store rule), then scatters by the BSDF (importance transport)
//     and survives Russian roulette with probability min(1, weight), so its
//     flux stays constant for reflectances <= 1.
//   - With media, it flies by delta tracking (core/scene/medium.h); at a real
//     collision it is stored in the volume map (when it has scattered before:
//     single scattering is done by light sampling) with its direction of
//     travel in `n`, survives with probability albedo and scatters by
//     Henyey-Greenstein, flux unchanged.
// The emission (core/lights/emitted_ray.h) and the walk
// (core/render/random_walk.h) are the light subpaths' (integrators/bidirectional/subpath.h);
// the photon draws its numbers from its Rng in sequence, and adds the roulette.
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

#include "core/lights/emission.h"
#include "core/photon_map/photon_map.h"
#include "core/render/integrator.h"
#include "core/scene/medium.h"

namespace tb {

inline constexpr uint64_t kPhotonStreamBase = uint64_t(1) << 48;

// Which surface hits become photons.
enum class SurfaceStore : uint8_t {
    All,      // every non-delta hit
    Caustic,  // L S+ D only (the caustic map); the path ends at its first diffuse event
    None,     // none (a volume-only batch)
};

// Which surface photons carry Photon::kSpecularPath, the mark estimators use
// to leave out light that another strategy computes.
enum class PhotonMark : uint8_t {
    SpecularChain,  // L S* D: direct and caustic photons
    Direct,         // L D: direct photons only
};

struct PhotonTraceSettings {
    int64_t count = 0;          // photons emitted (paths)
    uint64_t stream = kPhotonStreamBase;
    int maxStoredBounces = 4;   // store photons with at most this many events before them
    bool specular = true;       // general material code (false: all-diffuse fast path)
    bool media = false;         // delta tracking through the scene's media
    SurfaceStore surface = SurfaceStore::All;
    PhotonMark mark = PhotonMark::SpecularChain;
    bool storeVolume = false;   // volume photons at medium collisions (media only)
    MajorantMode majorant = MajorantMode::Grid;
    const EmissionDistribution* emission = nullptr;  // the luminaire choice (null: by power)
};

struct PhotonTraceResult {
    std::vector<Photon> photons;  // surface photons, in emission-index order
    std::vector<Photon> volume;   // volume photons, in emission-index order
    int64_t emitted = 0;
    uint64_t rays = 0;
};

// Runs in the calling TBB arena (parallel over chunks of photons).
PhotonTraceResult tracePhotons(const RenderContext& ctx, const PhotonTraceSettings& s);

// The smallest side of the scene's bounding box (a room's height in the seed scenes).
inline float smallestExtent(const Scene& scene) {
    const Vec3 e = scene.boundsMax() - scene.boundsMin();
    return std::max(1e-3f, std::min(e.x, std::min(e.y, e.z)));
}

// r_1 of a shrinking radius (ppm, vpm, bpm, vcm; the initial_radius key):
// `given` if > 0, else 0.02 x the smallest extent.
inline float initialRadius(const Scene& scene, float given) {
    return given > 0 ? given : 0.02f * smallestExtent(scene);
}

// Photons stored per emitted photon (global map), an upper bound in expectation
// for memory estimates: a path stores once per diffuse event, at most
// maxStoredBounces + 1 times, and survives a diffuse event with probability at
// most the largest diffuse reflectance R (delta events store nothing), so the
// count is at most min(maxStoredBounces + 1, 1 / (1 - R)). A caustic photon is
// stored at most once.
double storedPerEmittedBound(const Scene& scene, int maxStoredBounces);

// Bytes per stored photon for the estimate: the photon (32), the tree's
// reordered point (12), permutation (4) and nodes (~14 at leaf size 10):
// 61.9 measured for FLANN, 57.5 for nanoflann (testbed_bench), rounded up.
inline constexpr double kPhotonBytesEstimate = sizeof(Photon) + 32;

}  // namespace tb
