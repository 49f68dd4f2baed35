// Shared helpers for the integrator tests: render a scene and summarise the
// image as block means with standard errors estimated from the per-pass values
// (each pass is one independent sample per pixel, so pass values are i.i.d.).
// Markov-chain integrators (Capabilities::correlatedPasses) have correlated
// passes: their errors come from their independent chain groups instead
// (kChainGroups of them, each a whole estimate with its own b), with
// kChainGroups - 1 degrees of freedom (BlockImage::dof; thresholds by
// criticalValue, Student's t).
#pragma once

#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/input/parser.h"
#include "core/lights/image_emission.h"
#include "core/lights/light_sampler.h"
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

// The emission distribution light_paths=image builds for a scene, as the
// tests of it take it: 4096 camera paths of the default view at 64 x 48 and
// 5 bounces over the tree light sampler, power floor 0.1 (it keeps only the scene).
inline std::unique_ptr<tb::EmissionDistribution> imageEmission(const tb::Scene& scene) {
    const tb::Camera camera(tb::CameraParams{}, 64, 48);
    const tb::RenderContext ctx{scene, camera, 5, {}, 1};
    const tb::LightSampler tree(scene, tb::LightSamplerKind::Tree);
    return tb::imageDrivenEmission(ctx, tree, 4096, 0.1f);
}

struct BlockImage {
    int bx = 0, by = 0;                  // blocks across, down
    std::vector<double> mean, stderr_;   // per block
    std::vector<int> pixels;             // pixels counted per block (after masking)
    double imageMean = 0, imageStderr = 0;
    std::vector<float> image;
    tb::RenderStats stats;
    int dof = 0;  // degrees of freedom of the standard errors; 0: many (normal)
};

inline constexpr int kChainGroups = 32;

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
    const bool chains = tb::integratorInfo(rs.integrator).caps.correlatedPasses;
    std::vector<std::string> params = rs.params;
    if (chains) {
        bool groupsGiven = false;
        for (const std::string& p : params) groupsGiven |= p.rfind("groups=", 0) == 0;
        if (!groupsGiven) params.push_back("groups=" + std::to_string(kChainGroups));
        params.push_back("group_images=true");
    }
    auto integrator = tb::makeIntegrator(rs.integrator, tb::ParamMap::fromStrings(params));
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
        if (!chains) continue;
        // Block means of each group's own image; their spread over the groups.
        const std::vector<char>* mask = masks[j];
        const int G = out.film.layers() - 1;
        std::vector<double> g1(nb + 1, 0.0), g2(nb + 1, 0.0);
        for (int g = 0; g < G; ++g) {
            const std::vector<float> img = out.film.image(1 + g, out.stats.spp);
            std::vector<double> cur(nb + 1, 0.0);
            int total = 0;
            for (int y = 0; y < rs.height; ++y)
                for (int x = 0; x < rs.width; ++x) {
                    const int i = y * rs.width + x;
                    if (mask && !(*mask)[i]) continue;
                    cur[(y / rs.block) * b.bx + x / rs.block] += img[i];
                    cur[nb] += img[i], ++total;
                }
            for (int k = 0; k <= nb; ++k) {
                const int count = k < nb ? b.pixels[k] : total;
                const double v = count > 0 ? cur[k] / count : 0.0;
                g1[k] += v, g2[k] += v * v;
            }
        }
        auto groupStats = [&](int k, double& m, double& se) {
            m = g1[k] / G;
            se = std::sqrt(std::max(0.0, (g2[k] - G * m * m) / (G - 1)) / G);
        };
        for (int k = 0; k < nb; ++k) groupStats(k, b.mean[k], b.stderr_[k]);
        groupStats(nb, b.imageMean, b.imageStderr);
        b.dof = G - 1;
    }
    return bs;
}

inline BlockImage renderBlocks(const tb::Scene& scene, const RenderSpec& rs) {
    return std::move(renderBlocksMasks(scene, rs, {rs.mask})[0]);
}

// Two-sided tail of Student's t with nu degrees of freedom, P(|T| > t) =
// I_{nu / (nu + t^2)}(nu / 2, 1 / 2), the regularised incomplete beta by its
// continued fraction (modified Lentz; Abramowitz and Stegun 26.5.8).
inline double incompleteBeta(double a, double b, double x) {
    if (x <= 0) return 0;
    if (x >= 1) return 1;
    if (x > (a + 1) / (a + b + 2)) return 1 - incompleteBeta(b, a, 1 - x);
    const double front = std::exp(std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x)) / a;
    auto guard = [](double v) { return std::fabs(v) < 1e-300 ? 1e-300 : v; };
    double c = 1, d = 1 / guard(1 - (a + b) * x / (a + 1)), h = d;
    for (int m = 1; m <= 300; ++m) {
        const double even = m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m));
        d = 1 / guard(1 + even * d), c = guard(1 + even / c), h *= d * c;
        const double odd = -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1));
        d = 1 / guard(1 + odd * d), c = guard(1 + odd / c);
        const double step = d * c;
        h *= step;
        if (std::fabs(step - 1) < 1e-14) break;
    }
    return front * h;
}
inline double studentTwoSidedTail(double t, int nu) { return incompleteBeta(nu / 2.0, 0.5, nu / (nu + t * t)); }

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

// The same threshold from Student's t with nu degrees of freedom (nu = 0: the normal's).
inline double bonferroniT(double alpha, int m, int nu) {
    if (nu <= 0) return bonferroniZ(alpha, m);
    const double target = alpha / m;
    double lo = 0, hi = 1e4;
    for (int i = 0; i < 200; ++i) {
        const double mid = 0.5 * (lo + hi);
        (studentTwoSidedTail(mid, nu) > target ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}
// For a comparison of two estimates: the fewer degrees of freedom of the two
// (conservative for the difference's error).
inline int comparisonDof(int a, int b) { return a == 0 ? b : b == 0 ? a : std::min(a, b); }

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
