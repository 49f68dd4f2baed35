// Thread-local counters (pbrt-v4 util/stats.h in spirit): incremented on the
// hot path without synchronisation, summed by the driver per tile.
#pragma once

#include <cstdint>

namespace tb {

struct Counters {
    uint64_t rays = 0;        // closest-hit queries
    uint64_t shadowRays = 0;  // any-hit (occlusion) queries
    uint64_t invalidSamples = 0;  // NaN/Inf/negative values caught and dropped
    // Participating media (core/scene/medium.cpp): real collisions found by
    // delta tracking (medium vertices), ratio-tracking transmittance
    // estimates, and the tentative collisions both drew (their cost).
    uint64_t mediumCollisions = 0;
    uint64_t transmittanceEstimates = 0;
    uint64_t trackingSteps = 0;
    Counters operator-(const Counters& o) const {
        return {rays - o.rays,
                shadowRays - o.shadowRays,
                invalidSamples - o.invalidSamples,
                mediumCollisions - o.mediumCollisions,
                transmittanceEstimates - o.transmittanceEstimates,
                trackingSteps - o.trackingSteps};
    }
    Counters& operator+=(const Counters& o) {
        rays += o.rays, shadowRays += o.shadowRays, invalidSamples += o.invalidSamples;
        mediumCollisions += o.mediumCollisions, transmittanceEstimates += o.transmittanceEstimates;
        trackingSteps += o.trackingSteps;
        return *this;
    }
};

inline Counters& threadCounters() {
    static thread_local Counters c;
    return c;
}

}  // namespace tb
