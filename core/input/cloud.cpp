#include "core/input/cloud.h"

namespace tb {

namespace {
uint32_t le32(std::string_view b, size_t at) {
    return uint32_t(uint8_t(b[at])) | uint32_t(uint8_t(b[at + 1])) << 8 | uint32_t(uint8_t(b[at + 2])) << 16 |
           uint32_t(uint8_t(b[at + 3])) << 24;
}
}  // namespace

Cloud parseCloud(std::string_view bytes, const std::string& name) {
    if (bytes.size() < 12)
        throw CloudError(name + ": " + std::to_string(bytes.size()) +
                         " bytes, too short for the 12-byte header (three little-endian uint32 dimensions)");
    Cloud c;
    c.nx = le32(bytes, 0), c.ny = le32(bytes, 4), c.nz = le32(bytes, 8);
    const std::string dims = std::to_string(c.nx) + " x " + std::to_string(c.ny) + " x " + std::to_string(c.nz);
    if (c.nx == 0 || c.ny == 0 || c.nz == 0) throw CloudError(name + ": header dimensions " + dims + ", expected each >= 1");
    // Three factors < 2^32 each: the product can overflow 64 bits, so check
    // against the bytes present before multiplying further.
    const uint64_t payload = bytes.size() - 12;
    const uint64_t xy = uint64_t(c.nx) * c.ny;
    const bool fits = xy <= payload && c.nz <= payload / xy;  // xy >= 1
    const uint64_t voxels = fits ? xy * c.nz : 0;
    if (!fits || voxels != payload) {
        const std::string expected = fits ? "12 + " + dims + " = " + std::to_string(12 + voxels) + " bytes (it has trailing bytes)"
                                          : "12 + " + dims + " bytes (it is truncated)";
        throw CloudError(name + ": file is " + std::to_string(bytes.size()) + " bytes, expected " + expected);
    }
    c.density.assign(reinterpret_cast<const uint8_t*>(bytes.data()) + 12,
                     reinterpret_cast<const uint8_t*>(bytes.data()) + bytes.size());
    return c;
}

Cloud readCloud(const std::string& path, uint64_t maxBytes) {
    std::string bytes;
    try {
        bytes = readInputFile(path, "cloud volume", maxBytes);
    } catch (const InputFileError& e) {
        throw CloudError(e.what());
    }
    return parseCloud(bytes, path);
}

}  // namespace tb
