// Photon tracing through participating media (Jensen and Christensen 1998,
// "Efficient simulation of light transport in scenes with participating media
// using photon maps"): photons leave the luminaires as in core/photon_tracer.h
// (flux Le pi / pdfA / n each), fly by delta tracking (core/medium.h), and
//   - at a real medium collision are stored in the volume map (when they have
//     scattered at least once before: single scattering is done by light
//     sampling), then survive with probability albedo and scatter by
//     Henyey-Greenstein, flux unchanged;
//   - at a non-delta surface are stored in the surface map, flagged
//     kSpecularPath when direct (no event before), then scatter by the BSDF
//     with Russian roulette by its weight, as in core/photon_tracer.h.
// A volume photon stores its direction of travel in `n`. bounces = events
// before the photon's position; a photon is not traced past maxStoredBounces.
// Deterministic for any thread count (Rng(seed, stream, i), chunks in order).
#pragma once

#include "medium.h"
#include "photon_tracer.h"

namespace tb {

struct VolumePhotonTraceSettings {
    int64_t count = 0;
    uint64_t stream = kPhotonStreamBase;
    int maxStoredBounces = 4;
    bool storeSurface = true, storeVolume = true;
    MajorantMode majorant = MajorantMode::Grid;
};

struct VolumePhotonTraceResult {
    std::vector<Photon> surface, volume;  // in emission-index order
    int64_t emitted = 0;
    uint64_t rays = 0;
};

VolumePhotonTraceResult traceVolumePhotons(const RenderContext& ctx, const VolumePhotonTraceSettings& s);

}  // namespace tb
