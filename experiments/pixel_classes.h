// Pixel classes: which pixels of an image see a luminaire directly through
// their primary rays, which see a mirror or glass, and which see a diffuse
// point lit through them. A small bright fixture dominates an image's error
// through the pixels that see it (their noise comes from where in the pixel
// the camera ray lands), and methods differ most on what is seen through
// specular surfaces and on caustics, so errors are reported per class as well
// as over the image.
//
// The rule, computed once per scene + camera + image size from the geometry
// (no render): each pixel (x, y) shoots kProbesPerAxis^2 primary rays through
// the centres of a regular grid of sub-pixel cells, at raster positions
// (x + (i + 0.5) / 8, y + (j + 0.5) / 8), i, j = 0..7, and counts the rays
// whose first hit is emissive, and those whose first hit is a mirror or glass.
// Then, the first that applies:
//   luminaire       every probe hits a luminaire (the pixel lies wholly on one)
//   luminaire_edge  some but not all do (a fixture's antialiased edge)
//   beside          none does, but one of the 8 neighbouring pixels has a hit
//   specular        more than half of the probes first hit a mirror or glass
//                   (what is seen in a mirror or through glass)
//   caustic         the pixel centre's ray first hits a diffuse point x from
//                   which, of 64 stratified points on the luminaires (chosen
//                   by power, Scene::sampleLightPoint) that x and the
//                   luminaire face, more are seen through a mirror or glass
//                   (the segment's first hit is one) than directly: x's
//                   direct light arrives through specular surfaces (only in
//                   scenes with them)
//   rest            the others
// 8 x 8 probes, not fewer: the 0.1 m fixture of scene4 is seen nearly edge-on,
// a sliver thinner than a pixel. The "indirect" pixels (runs.csv's *_indirect
// columns, ImageError::rmseIndirect) are those that neither see a luminaire nor
// touch one: rest, specular and caustic.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace tb {

class Scene;
class Camera;

enum class PixelClass : uint8_t { rest = 0, beside = 1, luminaireEdge = 2, luminaire = 3, specular = 4, caustic = 5 };
inline constexpr int kPixelClassCount = 6;
inline constexpr int kCausticLightSamples = 64;
inline constexpr int kProbesPerAxis = 8;

// The names used in runs.csv's columns (mse_NAME, ...) and the mask EXR's header,
// indexed by the class's value.
inline constexpr std::array<const char*, kPixelClassCount> kPixelClassNames = {"rest",      "beside",   "luminaire_edge",
                                                                              "luminaire", "specular", "caustic"};
// Neither seeing a luminaire nor beside one.
inline bool isIndirect(PixelClass c) { return c == PixelClass::rest || c == PixelClass::specular || c == PixelClass::caustic; }

struct PixelClasses {
    int width = 0, height = 0;
    std::vector<PixelClass> cls;  // row-major, width x height
    std::array<int64_t, kPixelClassCount> count{};

    PixelClass at(int x, int y) const { return cls[size_t(y) * width + x]; }
    // 1 where the pixel sees no luminaire nor touches one (isIndirect).
    std::vector<char> indirectMask() const;
    // The classes as floats (the enum's values), for the mask EXR.
    std::vector<float> asImage() const;
};

PixelClasses computePixelClasses(const Scene& scene, const Camera& camera);

// What the mask EXR's "classes" attribute says: "0 rest, 1 beside, ...".
std::string pixelClassLegend();

}  // namespace tb
