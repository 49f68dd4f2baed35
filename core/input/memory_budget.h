// Memory a render needs, computed before anything large is allocated, and the
// check that refuses a run which would not fit (with the figure), instead of
// failing with std::bad_alloc part-way or driving the machine into swap.
#pragma once

#include <cstdint>
#include <string>

namespace tb {

// Bytes of the film and of the images made from it for a W x H render with
// `layers` layers (1 + the integrator's extra layers): the accumulation
// buffer (double per pixel per layer), the float images returned (one per
// layer) and the copy each EXR/PNG writer takes (one float per pixel per layer),
// plus, with a reference, its float image and the 2-byte-per-pixel masks.
uint64_t filmBytes(int width, int height, int layers, bool withReference);

// MemAvailable from /proc/meminfo; 0 if it cannot be read.
uint64_t availableMemoryBytes();

struct MemoryBudget {
    uint64_t film = 0;        // filmBytes()
    uint64_t integrator = 0;  // Integrator::memoryEstimate()
    uint64_t total() const { return film + integrator; }
};

// Throws std::runtime_error naming the figures when budget.total() exceeds
// limitBytes, or, with limitBytes == 0, what the machine has available.
void checkMemory(const MemoryBudget& budget, uint64_t limitBytes, const std::string& what);

}  // namespace tb
