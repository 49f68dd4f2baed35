// libFuzzer target: the cloud reader (core/input/cloud.h) on arbitrary bytes: a
// cloud whose size matches its header, or a CloudError.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/input/cloud.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    try {
        const tb::Cloud c = tb::parseCloud(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.cloud");
        if (uint64_t(c.nx) * c.ny * c.nz != c.density.size() || c.density.size() + 12 != size) __builtin_trap();
        volatile uint8_t last = c.at(c.nx - 1, c.ny - 1, c.nz - 1);  // in bounds (ASan checks)
        (void)last;
    } catch (const tb::CloudError&) {
    }
    return 0;
}
