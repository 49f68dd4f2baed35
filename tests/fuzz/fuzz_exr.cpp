// libFuzzer target: the EXR reference reader (core/input/image_io.h, decodeExr) on
// arbitrary bytes, with the pixel limit a run would use: an image, or a
// std::exception with a message. OpenEXR itself is Debian's uninstrumented
// library, so coverage guidance reaches only our side of the calls; ASan
// still sees every heap access made through our buffers.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "core/input/image_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string bytes(reinterpret_cast<const char*>(data), size);
    tb::ExrReadLimits limits;
    limits.maxPixels = uint64_t(1) << 22;  // 4 M pixels: keep each execution small
    try {
        const tb::Image img = tb::decodeExr(bytes, "fuzz.exr", limits);
        if (img.width <= 0 || img.height <= 0 || img.pixels.size() != size_t(img.width) * size_t(img.height)) __builtin_trap();
    } catch (const std::exception&) {
    }
    return 0;
}
