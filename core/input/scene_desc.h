// The scene as the file describes it: primitives with materials, before any
// acceleration structure is built. Format: ../scenes/README.md and SCENES.md.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/util/math.h"

namespace tb {

enum class MaterialType : uint8_t { Diffuse, Mirror, Dielectric, Luminaire };

// One achromatic material. R: reflectance (d, s, l); eta: refractive index (t);
// Le: emitted radiance from the front face (l only).
struct Material {
    MaterialType type = MaterialType::Diffuse;
    float R = 0;
    float eta = 1;
    float Le = 0;
    bool isDelta() const { return type == MaterialType::Mirror || type == MaterialType::Dielectric; }
    bool isEmissive() const { return type == MaterialType::Luminaire && Le > 0; }
};

struct QuadDesc {
    Vec3 v[4];
    Material material;
    int line = 0;
};

struct SphereDesc {
    Vec3 center;
    float radius = 1;
    Material material;
    int line = 0;
};

// `v x0 y0 z0 x1 y1 z1 GRID SIGMA_T ALBEDO G`: a box of participating
// medium with no surface. Density grid nx x ny x nz bytes, x fastest (a cloud
// file, or 1 x 1 x 1 of 255 for `const`); extinction = sigmaT * density / 255.
struct MediumDesc {
    Vec3 lo, hi;
    std::string grid;  // "const" or the cloud file's path as resolved
    uint32_t nx = 1, ny = 1, nz = 1;
    std::vector<uint8_t> density{255};
    float sigmaT = 0, albedo = 0, g = 0;
    int line = 0;
};

struct SceneDesc {
    std::string path;
    std::vector<QuadDesc> quads;
    std::vector<SphereDesc> spheres;
    std::vector<MediumDesc> media;
    int luminaireCount() const;
};

}  // namespace tb
