// Cloud density volumes (scenes/volume/cloud.64, cloud.128; scenes/README.md):
// a 12-byte header of three little-endian uint32 dimensions (nx, ny, nz), then
// nx * ny * nz unsigned bytes (density 0-255), x fastest, then y, then z:
// voxel (x, y, z) is at offset 12 + (z ny + y) nx + x. y is up. The file size
// must be exactly 12 + nx ny nz; voxel size is not in the file.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "core/input/input_file.h"

namespace tb {

struct CloudError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

struct Cloud {
    uint32_t nx = 0, ny = 0, nz = 0;
    std::vector<uint8_t> density;  // x fastest, then y, then z
    uint8_t at(uint32_t x, uint32_t y, uint32_t z) const { return density[(size_t(z) * ny + y) * nx + x]; }
};

// Every malformed input is a CloudError "name: what was expected".
Cloud parseCloud(std::string_view bytes, const std::string& name);
// The file must be a regular file of at most maxBytes (core/input/input_file.h).
Cloud readCloud(const std::string& path, uint64_t maxBytes = kDefaultMaxInputBytes);

}  // namespace tb
