// Thread-local counters (pbrt-v4 util/stats.h in spirit): incremented on the
// hot path without synchronisation, summed by the driver per tile.
#pragma once

#include <cstdint>

namespace tb {

struct Counters {
    uint64_t rays = 0;        // closest-hit queries
    uint64_t shadowRays = 0;  // any-hit (occlusion) queries
    uint64_t invalidSamples = 0;  // NaN/Inf/negative values caught and dropped
    Counters operator-(const Counters& o) const {
        return {rays - o.rays, shadowRays - o.shadowRays, invalidSamples - o.invalidSamples};
    }
};

inline Counters& threadCounters() {
    static thread_local Counters c;
    return c;
}

}  // namespace tb
