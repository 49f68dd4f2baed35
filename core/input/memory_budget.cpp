#include "core/input/memory_budget.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "core/input/input_file.h"

namespace tb {

uint64_t filmBytes(int width, int height, int layers, bool withReference) {
    if (width <= 0 || height <= 0 || layers <= 0) return 0;
    const uint64_t pixels = uint64_t(width) * uint64_t(height);  // < 2^32 * 2^32 / 2: no overflow below
    const uint64_t perPixel = uint64_t(layers) * (sizeof(double) + 2 * sizeof(float)) +
                              (withReference ? sizeof(float) + 2 * sizeof(char) : 0);
    return pixels * perPixel;
}

uint64_t availableMemoryBytes() {
    std::ifstream f("/proc/meminfo");
    std::string line;
    while (std::getline(f, line)) {
        if (line.rfind("MemAvailable:", 0) != 0) continue;
        std::istringstream in(line.substr(13));
        uint64_t kb = 0;
        if (in >> kb) return kb * 1024;
    }
    return 0;
}

void checkMemory(const MemoryBudget& budget, uint64_t limitBytes, const std::string& what) {
    const uint64_t avail = limitBytes ? limitBytes : availableMemoryBytes();
    if (avail == 0 || budget.total() <= avail) return;  // unknown: cannot judge, do not refuse
    std::string msg = what + " needs about " + formatBytes(budget.total()) + " (film and images " +
                      formatBytes(budget.film);
    if (budget.integrator) msg += ", integrator " + formatBytes(budget.integrator);
    msg += "), more than ";
    msg += limitBytes ? "the --max-memory limit of " + formatBytes(limitBytes)
                      : "the " + formatBytes(avail) + " this machine has available (MemAvailable; --max-memory overrides)";
    throw std::runtime_error(msg);
}

}  // namespace tb
