#include "experiments/pixel_classes.h"

#include "core/scene/camera.h"
#include "core/scene/scene.h"

namespace tb {

std::vector<char> PixelClasses::indirectMask() const {
    std::vector<char> m(cls.size());
    for (size_t i = 0; i < cls.size(); ++i) m[i] = isIndirect(cls[i]);
    return m;
}

namespace {

// The caustic rule at the diffuse point `hit` seen along `ray` (pixel_classes.h).
bool litThroughSpecular(const Scene& scene, const Ray& ray, const SurfaceHit& hit) {
    const Vec3 n = dot(hit.ng, ray.d) < 0 ? hit.ng : -hit.ng;  // the side the camera sees
    int direct = 0, specular = 0;
    constexpr int S = kCausticLightSamples, A = 8;
    for (int k = 0; k < S; ++k) {
        const LightPoint lp = scene.sampleLightPoint((float(k) + 0.5f) / S, {(float(k % A) + 0.5f) / A, (float(k / A) + 0.5f) / A});
        const Vec3 w = lp.p - hit.p;
        if (dot(w, n) <= 0 || dot(w, lp.ng) >= 0) continue;  // x or the luminaire faces away
        const auto h = scene.intersect(spawnRayTo(hit.p, n, lp.p, lp.ng));
        if (!h) ++direct;
        else if (scene.material(h->prim).isDelta()) ++specular;
    }
    return specular > direct;
}

}  // namespace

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
    const bool specularScene = scene.features().specular();
    std::vector<int> hits(size_t(W) * H, 0), deltaHits(size_t(W) * H, 0);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
            for (int k = 0; k < all; ++k) {
                const auto hit = scene.intersect(
                    camera.generateRay(float(x) + (float(k % P) + 0.5f) / P, float(y) + (float(k / P) + 0.5f) / P));
                if (!hit) continue;
                const Material& m = scene.material(hit->prim);
                if (m.isEmissive()) ++hits[size_t(y) * W + x];
                else if (m.isDelta()) ++deltaHits[size_t(y) * W + x];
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
            if (c == PixelClass::rest && 2 * deltaHits[size_t(y) * W + x] > all) c = PixelClass::specular;
            if (c == PixelClass::rest && specularScene) {
                const Ray ray = camera.generateRay(float(x) + 0.5f, float(y) + 0.5f);
                const auto hit = scene.intersect(ray);
                if (hit && !scene.material(hit->prim).isDelta() && !scene.material(hit->prim).isEmissive() &&
                    litThroughSpecular(scene, ray, *hit))
                    c = PixelClass::caustic;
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
