#include "integrators/bidirectional/emission_mis.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "core/render/params.h"

namespace tb {

EmissionMode parseEmissionMode(const std::string& v, const std::string& key) {
    if (v == "veach") return EmissionMode::Veach;
    if (v == "camera") return EmissionMode::Camera;
    if (v == "light") return EmissionMode::Light;
    if (v == "footprint") return EmissionMode::Footprint;
    throw ParamError("parameter '" + key + "': expected veach, camera, light or footprint, got '" + v + "'");
}

const char* emissionModeName(EmissionMode m) {
    switch (m) {
        case EmissionMode::Veach: return "veach";
        case EmissionMode::Camera: return "camera";
        case EmissionMode::Light: return "light";
        case EmissionMode::Footprint: return "footprint";
    }
    return "?";
}

float footprintKappa(double m1, double m2) {
    if (!(m2 > 0)) return 1;  // no emission seen: nothing to prefer
    const double var = m2 - m1 * m1;
    if (var <= 1e-6 * m2) return INFINITY;  // one radiance over the whole pixel
    return float(m2 / var);
}

namespace {
// Radiance seen directly through raster point (x, y): 0 through mirrors and
// glass (those paths have more than two vertices).
float directLe(const Scene& scene, const Camera& camera, float x, float y) {
    const Ray ray = camera.generateRay(x, y);
    const auto hit = scene.intersect(ray);
    if (!hit) return 0;
    const Material& m = scene.material(hit->prim);
    return m.isDelta() ? 0.0f : emittedRadiance(m, hit->ng, -ray.d);
}
}  // namespace

void EmissionFootprint::build(const Scene& scene, const Camera& camera) {
    const auto t0 = std::chrono::steady_clock::now();
    width_ = camera.width(), height_ = camera.height();
    kappa_.assign(size_t(width_) * size_t(height_), 1.0f);
    std::atomic<uint64_t> rays{0};
    std::atomic<int> cameraOnly{0}, mixed{0};
    tbb::parallel_for(tbb::blocked_range<int>(0, height_), [&](const tbb::blocked_range<int>& r) {
        uint64_t n = 0;
        int co = 0, mx = 0;
        for (int py = r.begin(); py < r.end(); ++py)
            for (int px = 0; px < width_; ++px) {
                // A 3 x 3 grid first; where it sees one radiance, that is taken as the pixel's.
                float first = 0;
                bool uniform = true;
                for (int k = 0; k < 9; ++k) {
                    const float Le = directLe(scene, camera, float(px) + (float(k % 3) + 0.5f) / 3,
                                              float(py) + (float(k / 3) + 0.5f) / 3);
                    if (k == 0) first = Le;
                    uniform &= Le == first;
                }
                n += 9;
                double m1 = first, m2 = double(first) * first;
                if (!uniform) {
                    m1 = m2 = 0;
                    for (int k = 0; k < 64; ++k) {
                        const double Le = directLe(scene, camera, float(px) + (float(k % 8) + 0.5f) / 8,
                                                   float(py) + (float(k / 8) + 0.5f) / 8);
                        m1 += Le / 64, m2 += Le * Le / 64;
                    }
                    n += 64;
                }
                const float kap = footprintKappa(m1, m2);
                kappa_[size_t(py) * width_ + px] = kap;
                co += std::isinf(kap), mx += !std::isinf(kap) && kap > 1;
            }
        rays += n, cameraOnly += co, mixed += mx;
    });
    probeRays_ = rays, cameraOnly_ = cameraOnly, mixed_ = mixed;
    seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

float EmissionFootprint::kappa(float x, float y) const {
    const int px = std::clamp(int(x), 0, width_ - 1), py = std::clamp(int(y), 0, height_ - 1);
    return kappa_[size_t(py) * width_ + px];
}

bool EmissionFootprint::cameraOnlyAt(const Camera& camera, Vec3 p) const {
    if (!builtFor(camera)) throw std::logic_error("footprint table not built for this camera (beginPass not called)");
    const auto cc = camera.connect(p);
    return cc && std::isinf(kappa(cc->rasterX, cc->rasterY));
}

float twoVertexWeight(const PathDensities& d, int s, EmissionMode mode, float exponent, float kappa) {
    switch (mode) {
        case EmissionMode::Veach: return misWeight(d, s, exponent);
        case EmissionMode::Camera: return s == 0 ? 1.0f : 0.0f;
        case EmissionMode::Light: return s == 1 ? 1.0f : 0.0f;
        case EmissionMode::Footprint: {
            // w(1,1) = lambda / (lambda + kappa), lambda = pL[0] / pC[0] (emission_mis.h).
            if (!(d.pC[0] > 0)) return s == 1 ? 1.0f : 0.0f;  // the camera cannot see x0
            if (std::isinf(kappa)) return s == 0 ? 1.0f : 0.0f;
            const double lambda = double(d.pL[0]) / d.pC[0];
            const double w1 = lambda / (lambda + double(kappa));
            return float(s == 1 ? w1 : 1 - w1);
        }
    }
    return 0;
}

}  // namespace tb
