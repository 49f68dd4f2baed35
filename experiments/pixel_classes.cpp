#include "experiments/pixel_classes.h"

#include "core/scene/camera.h"
#include "core/scene/scene.h"

namespace tb {

std::vector<char> PixelClasses::restMask() const {
    std::vector<char> m(cls.size());
    for (size_t i = 0; i < cls.size(); ++i) m[i] = cls[i] == PixelClass::rest;
    return m;
}

std::vector<float> PixelClasses::asImage() const {
    std::vector<float> v(cls.size());
    for (size_t i = 0; i < cls.size(); ++i) v[i] = float(static_cast<int>(cls[i]));
    return v;
}

PixelClasses computePixelClasses(const Scene& scene, const Camera& camera) {
    constexpr int P = kProbesPerAxis, all = P * P;
    PixelClasses pc;
    pc.width = camera.width(), pc.height = camera.height();
    const int W = pc.width, H = pc.height;
    std::vector<int> hits(size_t(W) * H, 0);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
            for (int k = 0; k < all; ++k) {
                const auto hit = scene.intersect(
                    camera.generateRay(float(x) + (float(k % P) + 0.5f) / P, float(y) + (float(k / P) + 0.5f) / P));
                if (hit && scene.material(hit->prim).isEmissive()) ++hits[size_t(y) * W + x];
            }
    pc.cls.assign(size_t(W) * H, PixelClass::rest);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const int h = hits[size_t(y) * W + x];
            PixelClass c = h == all ? PixelClass::luminaire : h > 0 ? PixelClass::luminaireEdge : PixelClass::rest;
            for (int dy = -1; dy <= 1 && c == PixelClass::rest; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    const int xx = x + dx, yy = y + dy;
                    if (xx >= 0 && yy >= 0 && xx < W && yy < H && hits[size_t(yy) * W + xx] > 0) c = PixelClass::beside;
                }
            pc.cls[size_t(y) * W + x] = c;
            ++pc.count[static_cast<int>(c)];
        }
    return pc;
}

std::string pixelClassLegend() {
    std::string s;
    for (int c = 0; c < kPixelClassCount; ++c) s += (c ? ", " : "") + std::to_string(c) + " " + kPixelClassNames[c];
    return s + " (experiments/pixel_classes.h: " + std::to_string(kProbesPerAxis) + " x " + std::to_string(kProbesPerAxis) +
           " primary rays per pixel at the centres of a regular sub-pixel grid)";
}

}  // namespace tb
