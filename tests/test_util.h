// Shared helpers for the integrator tests: render a scene and summarise the
// image as block means with standard errors estimated from the per-pass values
// (each pass is one independent sample per pixel, so pass values are i.i.d.).
#pragma once

#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/input/parser.h"
#include "core/render/render.h"
#include "core/scene/scene.h"
#include "integrators/registry.h"

namespace tbtest {

// scene0's closed room: six walls of reflectance 0.5 emitting 0.25, whose
// radiance is 0.5 everywhere in the limit; tests add spheres or media to it.
inline constexpr const char* kFurnaceRoom =
    "q -3 0 -3  -3 0 3  3 0 3  3 0 -3  l 0.5 0.25\n"
    "q -3 3 -3  3 3 -3  3 3 3  -3 3 3  l 0.5 0.25\n"
    "q -3 0 -3  3 0 -3  3 3 -3  -3 3 -3  l 0.5 0.25\n"
    "q -3 0 3  -3 3 3  3 3 3  3 0 3  l 0.5 0.25\n"
    "q -3 0 -3  -3 3 -3  -3 3 3  -3 0 3  l 0.5 0.25\n"
    "q 3 0 -3  3 0 3  3 3 3  3 3 -3  l 0.5 0.25\n";

inline std::unique_ptr<tb::Scene> loadScene(const std::string& nameOrText, bool isText = false) {
    const tb::SceneDesc d = isText ? tb::parseSceneText(nameOrText, "inline.geom")
                                   : tb::parseSceneFile(tb::resolveScenePath(nameOrText));
    return std::make_unique<tb::Scene>(d);
}

struct BlockImage {
    int bx = 0, by = 0;                  // blocks across, down
    std::vector<double> mean, stderr_;   // per block
    std::vector<int> pixels;             // pixels counted per block (after masking)
    double imageMean = 0, imageStderr = 0;
    std::vector<float> image;
    tb::RenderStats stats;
};

struct RenderSpec {
    std::string integrator = "pt";
    std::vector<std::string> params;
    int width = 48, height = 36, spp = 64, maxBounces = 5, threads = 0, block = 6;
    uint64_t seed = 7;
    tb::SamplerKind sampler = tb::SamplerKind::Independent;
    tb::ForcedEffects forced;
    const std::vector<char>* mask = nullptr;  // pixels to count (nullptr = all)
};

// One render summarised once per mask (nullptr = every pixel; rs.mask is not
// read): the statistics of each are those renderBlocks gives with that mask,
// bit for bit, since a mask only chooses the pixels counted, not what is rendered.
inline std::vector<BlockImage> renderBlocksMasks(const tb::Scene& scene, const RenderSpec& rs,
                                                 const std::vector<const std::vector<char>*>& masks) {
    const tb::Camera camera(tb::CameraParams{}, rs.width, rs.height);
    tb::RenderContext ctx{scene, camera, rs.maxBounces, rs.forced, rs.seed};
    auto integrator = tb::makeIntegrator(rs.integrator, tb::ParamMap::fromStrings(rs.params));
    const size_t nm = masks.size();
    std::vector<BlockImage> bs(nm);
    const int bx = (rs.width + rs.block - 1) / rs.block;
    const int by = (rs.height + rs.block - 1) / rs.block;
    const int nb = bx * by;
    for (size_t j = 0; j < nm; ++j) {
        BlockImage& b = bs[j];
        b.bx = bx, b.by = by;
        b.pixels.assign(nb, 0);
        for (int y = 0; y < rs.height; ++y)
            for (int x = 0; x < rs.width; ++x)
                if (!masks[j] || (*masks[j])[y * rs.width + x]) ++b.pixels[(y / rs.block) * b.bx + x / rs.block];
    }
    std::vector<std::vector<double>> prev(nm, std::vector<double>(nb + 1, 0.0)), s1 = prev, s2 = prev;
    tb::RenderSettings settings;
    settings.spp = rs.spp;
    settings.threads = rs.threads;
    settings.sampler = rs.sampler;
    auto onPass = [&](const tb::Film& film, int64_t, double) {
        const std::vector<float> sums = film.image(0, 1);  // running sums
        for (size_t j = 0; j < nm; ++j) {
            const std::vector<char>* mask = masks[j];
            const BlockImage& b = bs[j];
            std::vector<double> cur(nb + 1, 0.0);
            for (int y = 0; y < rs.height; ++y)
                for (int x = 0; x < rs.width; ++x) {
                    const int i = y * rs.width + x;
                    if (mask && !(*mask)[i]) continue;
                    cur[(y / rs.block) * b.bx + x / rs.block] += sums[i];
                    cur[nb] += sums[i];
                }
            for (int k = 0; k <= nb; ++k) {
                const int count = k < nb ? b.pixels[k] : [&] { int c = 0; for (int p : b.pixels) c += p; return c; }();
                const double v = count > 0 ? (cur[k] - prev[j][k]) / count : 0.0;  // this pass's block mean
                s1[j][k] += v, s2[j][k] += v * v, prev[j][k] = cur[k];
            }
        }
    };
    const tb::RenderOutput out = tb::render(ctx, *integrator, settings, onPass);
    const double P = double(out.stats.spp);
    for (size_t j = 0; j < nm; ++j) {
        BlockImage& b = bs[j];
        b.stats = out.stats;
        b.image = out.film.image(0, out.stats.spp);
        auto finish = [&](int k, double& m, double& se) {
            m = s1[j][k] / P;
            const double var = std::max(0.0, (s2[j][k] - P * m * m) / (P - 1));
            se = std::sqrt(var / P);
        };
        b.mean.resize(nb), b.stderr_.resize(nb);
        for (int k = 0; k < nb; ++k) finish(k, b.mean[k], b.stderr_[k]);
        finish(nb, b.imageMean, b.imageStderr);
    }
    return bs;
}

inline BlockImage renderBlocks(const tb::Scene& scene, const RenderSpec& rs) {
    return std::move(renderBlocksMasks(scene, rs, {rs.mask})[0]);
}

// Two-sided z threshold for family-wise false-alarm rate alpha over m tests
// (Bonferroni): Phi^-1(1 - alpha / (2 m)), by bisection on erfc.
inline double bonferroniZ(double alpha, int m) {
    const double target = alpha / m;  // two-sided tail mass per test
    double lo = 0, hi = 20;
    for (int i = 0; i < 200; ++i) {
        const double mid = 0.5 * (lo + hi);
        (std::erfc(mid / std::sqrt(2.0)) > target ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

// Pixels whose first camera hit (centre and four corners) is a non-delta
// surface: the only pixels the light tracer can estimate (t = 1 strategies
// cannot connect through a mirror or glass next to the eye).
inline std::vector<char> nonDeltaFirstHitMask(const tb::Scene& scene, int w, int h) {
    const tb::Camera camera(tb::CameraParams{}, w, h);
    std::vector<char> mask(size_t(w) * h, 1);
    const float off[5][2] = {{0.5f, 0.5f}, {0.01f, 0.01f}, {0.99f, 0.01f}, {0.01f, 0.99f}, {0.99f, 0.99f}};
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (const auto& o : off) {
                const auto hit = scene.intersect(camera.generateRay(float(x) + o[0], float(y) + o[1]));
                if (!hit || scene.material(hit->prim).isDelta()) mask[size_t(y) * w + x] = 0;
            }
    return mask;
}

}  // namespace tbtest
