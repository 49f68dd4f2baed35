// Light selection (core/lights/light_sampler.h) and emission (core/lights/emission.h):
// sampling against the claimed pmf, the selected point's density, MIS with a
// light sampler in BDPT, and that every integrator still converges to the
// same image with every light sampler.
//
// Tolerances and seeds:
// - Chi-square tests (Pearson, cells below 5 expected pooled, tests/chi2.h)
//   reject at p < 1e-6 each; binomial frequency checks at 5 sigma two-sided
//   (5.7e-7 each). With the 2 scenes x 4 samplers x 8 points x (2 chi-square
//   + at most 100 frequency checks) of this file, the family-wise false-alarm
//   rate stays below 4e-3 (Bonferroni). Seeds: Rng(kSeed, point, sample).
// - Image tests use tests/test_util.h: block means with standard errors from
//   the per-pass values, Bonferroni over blocks at family-wise 1e-3 per case,
//   seeds 7 and 11 (RenderSpec).
// - Deterministic identities (pmf sums, pmf returned = pmf evaluated, MIS
//   weights against explicit products) use float-rounding tolerances.
#include <gtest/gtest.h>

#include <cstring>
#include <set>
#include <thread>

#include "tests/chi2.h"
#include "core/lights/light_cache.h"
#include "core/lights/emission.h"
#include "core/lights/emitted_ray.h"
#include "core/lights/image_emission.h"
#include "core/lights/light_sampler.h"
#include "core/render/params.h"
#include "integrators/bidirectional/subpath.h"
#include "tests/test_util.h"

namespace {

using tbtest::BlockImage;
using tbtest::RenderSpec;

constexpr uint64_t kSeed = 20261213;
constexpr double kChi2Alpha = 1e-6;
constexpr double kAlpha = 1e-3;

struct ShadingPoint {
    tb::Vec3 p, n;
};

// Shading points: first hits of camera rays in the default view, and points
// on random primitives anywhere in the scene (other rooms of scene9 too),
// with either side's normal.
std::vector<ShadingPoint> shadingPoints(const tb::Scene& scene, int count) {
    std::vector<ShadingPoint> pts;
    const tb::Camera camera(tb::CameraParams{}, 64, 48);
    for (int k = 0; pts.size() < size_t(count); ++k) {
        tb::Rng rng(kSeed, 1000 + k, 0);
        if (k % 2 == 0) {
            const auto hit = scene.intersect(camera.generateRay(rng.uniform() * 64, rng.uniform() * 48));
            if (hit && !scene.material(hit->prim).isEmissive()) pts.push_back({hit->p, hit->ng});
        } else {
            const int prim = std::min(int(rng.uniform() * float(scene.primitiveCount())), scene.primitiveCount() - 1);
            if (scene.material(prim).isEmissive()) continue;
            tb::Vec3 p, n;
            tb::samplePrimitiveArea(scene.primitive(prim), {rng.uniform(), rng.uniform()}, &p, &n);
            pts.push_back({p, rng.uniform() < 0.5f ? n : -n});
        }
    }
    return pts;
}

struct SamplerCase {
    std::string scene;
    tb::LightSamplerKind kind;
};

void PrintTo(const SamplerCase& c, std::ostream* os) { *os << c.scene << " " << tb::lightSamplerName(c.kind); }

class Selection : public testing::TestWithParam<SamplerCase> {};

// The light chosen by sample() follows pmf(): chi-square over lights, a
// binomial check of each frequent light's frequency, pmf() summing to 1, and
// sample() returning the pmf that pmf() evaluates for its light.
TEST_P(Selection, FrequenciesMatchThePmf) {
    const auto scene = tbtest::loadScene(GetParam().scene);
    const tb::LightSampler sampler(*scene, GetParam().kind);
    ASSERT_EQ(sampler.kind(), GetParam().kind);
    const int L = scene->lightCount(), N = 200000;
    int frequencyChecks = 0, pointIndex = 0;
    for (const ShadingPoint& sp : shadingPoints(*scene, 8)) {
        std::vector<double> pmf(L), obs(L, 0.0), expected(L);
        double sum = 0;
        for (int l = 0; l < L; ++l) sum += pmf[l] = sampler.pmf(sp.p, sp.n, l);
        ASSERT_NEAR(sum, 1.0, 1e-4) << "pmf does not sum to 1";
        for (int k = 0; k < N; ++k) {
            tb::Rng rng(kSeed, uint64_t(pointIndex), uint64_t(k));
            const tb::LightChoice c = sampler.sample(sp.p, sp.n, rng.uniform());
            ASSERT_GE(c.light, 0);
            ASSERT_GT(c.pmf, 0);
            if (k < 2000) {
                ASSERT_NEAR(c.pmf, pmf[c.light], 1e-6 * pmf[c.light]) << "sample() and pmf() disagree";
            }
            obs[c.light] += 1;
        }
        for (int l = 0; l < L; ++l) expected[l] = N * pmf[l];
        const tbtest::Chi2Result r = tbtest::chi2Test(obs, expected);
        EXPECT_GT(r.p, kChi2Alpha) << r.describe();
        for (int l = 0; l < L; ++l) {
            if (expected[l] < 100) continue;  // the chi-square covers the rare ones
            const double sd = std::sqrt(N * pmf[l] * (1 - pmf[l]));
            EXPECT_LE(std::fabs(obs[l] - expected[l]), 5 * sd) << "light " << l << " pmf " << pmf[l];
        }
        ++frequencyChecks, ++pointIndex;
    }
    EXPECT_EQ(frequencyChecks, 8);
}

// The selected point: (light, 4 x 4 cell of the quad's parameter square)
// against pdfA times the cell's area, pdfA = pmf / area.
TEST_P(Selection, SelectedPointDensityMatches) {
    const auto scene = tbtest::loadScene(GetParam().scene);
    const tb::LightSampler sampler(*scene, GetParam().kind);
    const int L = scene->lightCount(), N = 200000, G = 4;
    int pointIndex = 0;
    for (const ShadingPoint& sp : shadingPoints(*scene, 8)) {
        std::vector<double> obs(L * G * G, 0.0), expected(L * G * G, 0.0);
        for (int l = 0; l < L; ++l) {
            const tb::Primitive& q = scene->primitive(scene->lightPrim(l));
            ASSERT_TRUE(q.kind == tb::Primitive::Kind::Quad && q.parallelogram) << "test bins parallelograms";
            const float pdfA = sampler.pdfA(sp.p, sp.n, scene->lightPrim(l));
            for (int c = 0; c < G * G; ++c) expected[l * G * G + c] = N * pdfA * q.area / (G * G);
        }
        for (int k = 0; k < N; ++k) {
            tb::Rng rng(kSeed + 1, uint64_t(pointIndex), uint64_t(k));
            const float uL = rng.uniform(), u0 = rng.uniform(), u1 = rng.uniform();
            const tb::LightPoint lp = sampler.sampleLightPoint(sp.p, sp.n, uL, {u0, u1});
            ASSERT_GT(lp.pdfA, 0);
            const int l = scene->lightIndex(lp.prim);
            const tb::Primitive& q = scene->primitive(lp.prim);
            ASSERT_NEAR(lp.pdfA, sampler.pdfA(sp.p, sp.n, lp.prim), 1e-6f * lp.pdfA);
            const tb::Vec3 e1 = q.v[1] - q.v[0], e3 = q.v[3] - q.v[0], d = lp.p - q.v[0];
            const float a = tb::dot(d, e1) / tb::lengthSquared(e1), b = tb::dot(d, e3) / tb::lengthSquared(e3);
            const int ia = std::clamp(int(a * G), 0, G - 1), ib = std::clamp(int(b * G), 0, G - 1);
            obs[l * G * G + ib * G + ia] += 1;
        }
        const tbtest::Chi2Result r = tbtest::chi2Test(obs, expected);
        EXPECT_GT(r.p, kChi2Alpha) << r.describe();
        ++pointIndex;
    }
}

INSTANTIATE_TEST_SUITE_P(Scenes, Selection,
                         testing::Values(SamplerCase{"scene8.geom", tb::LightSamplerKind::Power},
                                         SamplerCase{"scene8.geom", tb::LightSamplerKind::Uniform},
                                         SamplerCase{"scene8.geom", tb::LightSamplerKind::Tree},
                                         SamplerCase{"scene9.geom", tb::LightSamplerKind::Power},
                                         SamplerCase{"scene9.geom", tb::LightSamplerKind::Uniform},
                                         SamplerCase{"scene9.geom", tb::LightSamplerKind::Tree},
                                         SamplerCase{"scene8.geom", tb::LightSamplerKind::Spatial},
                                         SamplerCase{"scene9.geom", tb::LightSamplerKind::Spatial}),
                         [](const auto& info) {
                             return info.param.scene.substr(0, info.param.scene.find('.')) + "_" +
                                    tb::lightSamplerName(info.param.kind);
                         });

// The tree's zero importance is conservative: wherever a light's centre is in
// front of it and the receiver's plane does not hide it, the pmf is positive.
// And it does its job: under a fixture of scene9, that fixture gets at least
// a fifth of the probability (power gives it 1 / 100).
TEST(LightTree, ZeroOnlyWhereNoLightCanReach) {
    const auto scene = tbtest::loadScene("scene9.geom");
    const tb::LightSampler tree(*scene, tb::LightSamplerKind::Tree);
    int checked = 0;
    for (const ShadingPoint& sp : shadingPoints(*scene, 400))
        for (int l = 0; l < scene->lightCount(); l += 7) {
            const tb::Primitive& q = scene->primitive(scene->lightPrim(l));
            const tb::Vec3 c = (q.v[0] + q.v[2]) * 0.5f, d = sp.p - c;
            const float dist = tb::length(d);
            if (tb::dot(q.n, d) > 0.01f * dist && std::fabs(tb::dot(sp.n, d)) > 0.01f * dist) {
                EXPECT_GT(tree.pmf(sp.p, sp.n, l), 0.0f) << "light " << l;
                ++checked;
            }
        }
    EXPECT_GT(checked, 1000);
    for (int l = 0; l < scene->lightCount(); l += 11) {
        const tb::Primitive& q = scene->primitive(scene->lightPrim(l));
        const tb::Vec3 c = (q.v[0] + q.v[2]) * 0.5f;
        const tb::Vec3 floor{c.x + 0.4f, 0.0f, c.z - 0.3f};
        EXPECT_GT(tree.pmf(floor, {0, 1, 0}, l), 0.2f) << "light " << l;
    }
    EXPECT_EQ(tree.nodeCount(), 2 * scene->lightCount() - 1);
    EXPECT_LE(tree.depth(), 9);  // median split: ceil(log2 100) + 1 levels
}

// The traversal's 4-wide importance kernel (distance-scaled cosines, no
// division or trigonometry) computes the scalar reference, pbrt-v4's
// LightBounds::Importance as NodeBounds::importanceRatio writes it, for random
// boxes, cones (point-like to full sphere), emission half-angles, points in
// and outside the bounding sphere, two-sided and absent (n = 0) normals. The
// two round differently: sin from sqrt(1 - cos^2) loses up to sqrt(2 eps)
// ~ 5e-4 near cos = 1, so the tolerance is 2e-3 of the bound phi / d2 (the
// largest importance the node can have). Points within 1e-3 of the bounding
// sphere are skipped: the importance jumps there (inside: every direction
// counts) in both. Seed: Rng(kSeed, 7000, trial).
TEST(LightTree, BlockImportanceMatchesTheScalarReference) {
    constexpr int kLanes = tb::LightSampler::Block::kLanes;
    int compared = 0, nonzero = 0, inside = 0;
    for (int trial = 0; trial < 4000; ++trial) {
        tb::Rng rng(kSeed, 7000, uint64_t(trial));
        tb::LightSampler::Block block;
        tb::LightSampler::NodeBounds nb[kLanes];
        for (int lane = 0; lane < kLanes; ++lane) {
            tb::LightBounds lb;
            const tb::Vec3 lo{rng.uniform() * 4 - 2, rng.uniform() * 4 - 2, rng.uniform() * 4 - 2};
            const float e = lane % 3 == 0 ? 0.01f : 1.5f;  // small (a fixture) or large (an inner node)
            lb.bmin = lo, lb.bmax = lo + tb::Vec3{rng.uniform() * e, rng.uniform() * e, rng.uniform() * e};
            lb.w = tb::sampleUniformSphere({rng.uniform(), rng.uniform()});
            const int cone = trial % 4;  // one normal, a random cone, a hemisphere, every direction
            lb.cosThetaO = cone == 0 ? 1.0f : cone == 1 ? std::cos(rng.uniform() * tb::kPi) : cone == 2 ? 0.0f : -1.0f;
            lb.cosThetaE = lane % 2 == 0 ? 0.0f : std::cos(rng.uniform() * tb::kPi / 2);
            lb.phi = 0.1f + 10 * rng.uniform();
            nb[lane] = tb::LightSampler::NodeBounds::from(lb);
            block.set(lane, nb[lane]);
        }
        const tb::Vec3 p = trial % 3 == 0  // every third point near a node, often inside its sphere
                               ? nb[trial % kLanes].pc + tb::Vec3{rng.uniform() - 0.5f, rng.uniform() - 0.5f, rng.uniform() - 0.5f}
                               : tb::Vec3{rng.uniform() * 8 - 4, rng.uniform() * 8 - 4, rng.uniform() * 8 - 4};
        const tb::Vec3 n = trial % 5 == 0 ? tb::Vec3{0, 0, 0} : tb::sampleUniformSphere({rng.uniform(), rng.uniform()});
        float num[kLanes], d2[kLanes];
        tb::LightSampler::importanceBlock(block, p, n, num, d2);
        for (int lane = 0; lane < kLanes; ++lane) {
            const float dc = tb::length(p - nb[lane].pc);
            if (std::fabs(dc - nb[lane].r) < 1e-3f) continue;
            const tb::LightSampler::Importance ref = nb[lane].importanceRatio(p, n);
            const double bound = nb[lane].phi / ref.d2;
            ASSERT_FLOAT_EQ(d2[lane], ref.d2);
            EXPECT_NEAR(double(num[lane]) / d2[lane], double(ref.num) / ref.d2, 2e-3 * bound)
                << "trial " << trial << " lane " << lane;
            ++compared, nonzero += ref.num > 0, inside += dc < nb[lane].r;
        }
    }
    // Every case occurred: zero importance (behind the cone or the emission angle), positive, inside.
    EXPECT_GT(compared, 30000);
    EXPECT_GT(nonzero, compared / 4);
    EXPECT_LT(nonzero, compared - 1000);
    EXPECT_GT(inside, 500);
}

// misWeight with strategy 1's own density for vertex 0 (pL0s1) equals
// p_s^beta / sum_i p_i^beta with explicit products, where p_1 uses pL0s1 and
// every other strategy pL[0]; weights sum to 1. Random densities, seed kSeed.
TEST(MisWeight, StrategyOneWithItsOwnLightDensity) {
    for (int k = 0; k < 2000; ++k) {
        tb::Rng rng(kSeed, 77, uint64_t(k));
        tb::PathDensities d;
        d.n = 2 + int(rng.uniform() * 7);
        for (int i = 0; i < d.n; ++i) d.pL[i] = 0.05f + 3 * rng.uniform(), d.pC[i] = 0.05f + 3 * rng.uniform();
        d.pL[d.n - 1] = 0;
        if (k % 5 == 0) d.delta[1 + int(rng.uniform() * float(d.n - 2))] = d.n > 2;
        d.pL0s1 = k % 7 == 0 ? 0.0f : 0.01f + 5 * rng.uniform();
        std::vector<double> p(d.n + 1, 1.0);
        for (int i = 0; i <= d.n; ++i)
            for (int j = 0; j < d.n; ++j) p[i] *= j < i ? (j == 0 && i == 1 ? d.pL0s1 : d.pL[j]) : d.pC[j];
        for (float beta : {1.0f, 2.0f}) {
            double denom = 0, sum = 0;
            for (int i = 0; i <= d.n; ++i)
                if (tb::strategyValid(d, i)) denom += std::pow(p[i], beta);
            for (int s = 0; s <= d.n; ++s) {
                if (!tb::strategyValid(d, s) || p[s] == 0) continue;
                const double w = tb::misWeight(d, s, beta);
                EXPECT_NEAR(w, std::pow(p[s], beta) / denom, 1e-4 * std::max(1.0, w)) << "case " << k << " s " << s;
                sum += w;
            }
            EXPECT_NEAR(sum, 1.0, 1e-4) << "case " << k << " beta " << beta;
        }
    }
}

// ---------------------------------------------------------------- images

void expectBlocksNear(const BlockImage& b, double expected, const std::string& what) {
    int m = 0;
    for (int p : b.pixels) m += p > 0;
    const double z = tbtest::bonferroniZ(kAlpha, m);
    for (size_t k = 0; k < b.mean.size(); ++k) {
        if (b.pixels[k] == 0) continue;
        const double se = std::max(b.stderr_[k], 1e-6 * expected);
        EXPECT_LE(std::fabs(b.mean[k] - expected), z * se) << what << " block " << k << ": " << b.mean[k] << " se " << se;
    }
}

struct Config {
    std::string integrator;
    std::vector<std::string> params;
};

std::string describe(const Config& c) {
    std::string s = c.integrator;
    for (const auto& p : c.params) s += " " + p;
    return s;
}

const std::vector<Config> kEveryLightChoice = {
    {"pt", {"light_sampler=power"}},
    {"pt", {"light_sampler=uniform"}},
    {"pt", {"light_sampler=tree"}},
    {"pt", {"light_sampler=spatial"}},
    {"bdpt", {"light_sampler=power", "light_paths=power"}},
    {"bdpt", {"light_sampler=uniform", "light_paths=power"}},
    {"bdpt", {"light_sampler=tree", "light_paths=power"}},
    {"bdpt", {"light_sampler=power", "light_paths=image"}},
    {"bdpt", {"light_sampler=tree", "light_paths=image"}},
    {"bdpt", {"light_sampler=spatial", "light_paths=image"}},
    {"lt", {"light_paths=image"}},
};

// scene0 has six luminaires (every wall l 0.5 0.25): L = 0.5 (1 - 0.5^6) at
// 5 levels, in every pixel, whichever light each strategy picks.
TEST(LightChoiceFurnace, Scene0MatchesClosedFormWithEveryLightChoice) {
    const auto scene = tbtest::loadScene("scene0.geom");
    ASSERT_EQ(scene->lightCount(), 6);
    for (const Config& c : kEveryLightChoice) {
        RenderSpec rs;
        rs.integrator = c.integrator;
        rs.params = c.params;
        rs.spp = 32;
        const BlockImage b = tbtest::renderBlocks(*scene, rs);
        const double expected = 0.5 * (1 - std::pow(0.5, 6));
        ASSERT_LT(b.imageStderr, 0.01 * expected) << describe(c) << ": too noisy to detect a 1% bias";
        expectBlocksNear(b, expected, describe(c));
        EXPECT_EQ(b.stats.counters.invalidSamples, 0u) << describe(c);
    }
}

// The same furnace around a glass and a mirror sphere (paths through delta
// vertices, where strategy 1 is invalid at some vertices): uniform 0.5 in the
// limit, truncation bias at 20 levels below 6.2e-5 (integrator_test.cpp).
TEST(LightChoiceFurnace, GlassAndMirrorFurnaceWithLightSamplers) {
    const std::string text =
        std::string(tbtest::kFurnaceRoom) +
        "s 0.6 0.8 0.2 0.6 t 1.5\n"
        "s -1.0 1.0 0.9 0.6 s 1\n";
    const auto scene = tbtest::loadScene(text, true);
    for (const Config& c : {Config{"pt", {"light_sampler=tree"}}, Config{"bdpt", {"light_sampler=tree", "light_paths=image"}},
                            Config{"pt", {"light_sampler=spatial"}}}) {
        RenderSpec rs;
        rs.integrator = c.integrator;
        rs.params = c.params;
        rs.maxBounces = 20;
        rs.spp = c.integrator == "bdpt" ? 24 : 64;
        const BlockImage b = tbtest::renderBlocks(*scene, rs);
        ASSERT_LT(b.imageStderr, 0.005) << describe(c);
        int m = 0;
        for (int p : b.pixels) m += p > 0;
        const double z = tbtest::bonferroniZ(kAlpha, m);
        for (size_t k = 0; k < b.mean.size(); ++k)
            EXPECT_LE(std::fabs(b.mean[k] - 0.5), z * b.stderr_[k] + 6.2e-5) << describe(c) << " block " << k;
    }
}

// Per-block agreement with pt using power (today's estimator): se =
// sqrt(se_a^2 + se_b^2), Bonferroni over blocks, family-wise 1e-3 per case.
// One case per scene: pt's reference with `power` is rendered once (the same
// seed, size and spp for every estimator, so the same image) and each
// estimator is compared with it in turn, as a pair of its own (alpha 1e-3 per
// pair, Bonferroni over blocks).
struct AgreeEstimator {
    Config config;
    int spp;
};
struct AgreeCase {
    std::string scene;
    std::vector<AgreeEstimator> estimators;
};

void PrintTo(const AgreeCase& c, std::ostream* os) {
    *os << c.scene;
    for (const auto& e : c.estimators) *os << ", " << describe(e.config);
}

class LightChoiceAgreement : public testing::TestWithParam<AgreeCase> {};

void expectMatchesPathTracerWithPower(const tb::Scene& scene, const std::string& sceneName, const AgreeEstimator& e,
                                      const BlockImage& ref) {
    RenderSpec rs;
    rs.width = 48, rs.height = 36, rs.block = 12;
    rs.integrator = e.config.integrator;
    rs.params = e.config.params;
    rs.seed = 11;
    rs.spp = e.spp;
    const BlockImage b = tbtest::renderBlocks(scene, rs);
    int m = 0;
    std::vector<double> rel;
    for (size_t k = 0; k < b.mean.size(); ++k)
        if (b.pixels[k] > 0) ++m, rel.push_back(std::hypot(ref.stderr_[k], b.stderr_[k]) / std::max(1e-9, ref.mean[k]));
    std::sort(rel.begin(), rel.end());
    // Power: the median block's difference is known to 3%, so a bias of 10% in a block fails.
    ASSERT_LT(rel[rel.size() / 2], 0.03) << "too noisy to compare";
    const double z = tbtest::bonferroniZ(kAlpha, m + 1);
    for (size_t k = 0; k < b.mean.size(); ++k) {
        if (b.pixels[k] == 0) continue;
        const double se = std::hypot(ref.stderr_[k], b.stderr_[k]);
        EXPECT_LE(std::fabs(b.mean[k] - ref.mean[k]), z * se)
            << sceneName << " " << describe(e.config) << " block " << k << ": " << b.mean[k] << " vs " << ref.mean[k] << " se " << se;
    }
    EXPECT_LE(std::fabs(b.imageMean - ref.imageMean), z * std::hypot(ref.imageStderr, b.imageStderr));
}

TEST_P(LightChoiceAgreement, MatchesPathTracerWithPower) {
    const AgreeCase& c = GetParam();
    const auto scene = tbtest::loadScene(c.scene);
    RenderSpec rs;
    rs.width = 48, rs.height = 36, rs.block = 12;
    rs.integrator = "pt";
    rs.params = {"light_sampler=power"};
    rs.spp = 1024;
    const BlockImage ref = tbtest::renderBlocks(*scene, rs);
    for (const AgreeEstimator& e : c.estimators) {
        SCOPED_TRACE(c.scene + " " + describe(e.config));
        expectMatchesPathTracerWithPower(*scene, c.scene, e, ref);
    }
}

INSTANTIATE_TEST_SUITE_P(
    Scenes, LightChoiceAgreement,
    testing::Values(AgreeCase{"scene8.geom",
                              {{{"pt", {"light_sampler=tree"}}, 512},
                               {{"pt", {"light_sampler=spatial"}}, 512},
                               {{"bdpt", {"light_sampler=spatial", "light_paths=image"}}, 256},
                               {{"bdpt", {"light_sampler=tree", "light_paths=power"}}, 256},
                               {{"bdpt", {"light_sampler=tree", "light_paths=image"}}, 256},
                               {{"lt", {"light_paths=image"}}, 1024}}},
                    AgreeCase{"scene9.geom", {{{"pt", {"light_sampler=tree"}}, 512}, {{"pt", {"light_sampler=spatial"}}, 512}}},
                    AgreeCase{"scene10.geom", {{{"pt", {"light_sampler=tree"}}, 512}, {{"pt", {"light_sampler=spatial"}}, 512}}}),
    [](const auto& info) { return info.param.scene.substr(0, info.param.scene.find('.')); });

// The photon mappers' direct light (pm: light sample and cosine sample with
// MIS; vpm: the same at surfaces) with each light sampler against the same
// integrator with `power`. Without photons (photons=0: empty maps) the image
// is that direct light alone, unbiased for every sampler, with little noise:
// dividing the light sample by the power pdf instead of the sampler's fails
// here. (An MIS weight with the power pdf, 0.2% off on scene8, is below what
// these 256 passes can resolve.) se = sqrt(se_a^2 + se_b^2) from per-pass
// values, Bonferroni over blocks, family-wise 1e-3 per case, seed 7.
TEST(LightChoiceAgreement, PhotonMappersMatchTheirPowerSelves) {
    const auto scene = tbtest::loadScene("scene8.geom");
    for (const std::string integrator : {"pm", "vpm"}) {
        RenderSpec rs;
        rs.width = 48, rs.height = 36, rs.block = 12, rs.spp = 256;
        rs.integrator = integrator;
        const std::string none = integrator == "pm" ? "caustic_photons=0" : "volume_photons=0";
        rs.params = {"photons=0", none, "light_sampler=power"};
        const BlockImage ref = tbtest::renderBlocks(*scene, rs);
        ASSERT_GT(ref.imageMean, 0) << integrator;
        for (const std::string kind : {"spatial", "tree"}) {
            rs.params = {"photons=0", none, "light_sampler=" + kind};
            const BlockImage b = tbtest::renderBlocks(*scene, rs);
            int m = 0;
            for (size_t k = 0; k < b.mean.size(); ++k) m += b.pixels[k] > 0;
            const double z = tbtest::bonferroniZ(kAlpha, m);
            int differ = 0;
            for (size_t k = 0; k < b.mean.size(); ++k) {
                if (b.pixels[k] == 0) continue;
                const double se = std::hypot(ref.stderr_[k], b.stderr_[k]);
                differ += b.mean[k] != ref.mean[k];
                EXPECT_LE(std::fabs(b.mean[k] - ref.mean[k]), z * se) << integrator << " " << kind << " block " << k;
            }
            EXPECT_GT(differ, m / 2) << integrator << " " << kind << ": the light sampler was not used";
        }
    }
}

// One-light scenes skip light selection and emission estimates: every choice
// gives the same bits as power (today's code path).
TEST(OneLight, EveryChoiceIsBitIdentical) {
    for (const char* name : {"scene3.geom", "scene5.geom"}) {
        const auto scene = tbtest::loadScene(name);
        for (const std::string integrator : {"pt", "bdpt", "lt", "pm", "vpm"}) {
            const bool photons = integrator == "pm" || integrator == "vpm";
            const std::vector<std::string> extra = photons ? std::vector<std::string>{"photons=2000"} : std::vector<std::string>{};
            auto with = [&](std::vector<std::string> p) {
                p.insert(p.end(), extra.begin(), extra.end());
                return p;
            };
            RenderSpec rs;
            rs.integrator = integrator;
            rs.width = 40, rs.height = 30, rs.spp = 4;
            rs.params = integrator == "lt"     ? with({"light_paths=power"})
                        : integrator == "bdpt" ? with({"light_sampler=power", "light_paths=power"})
                                               : with({"light_sampler=power"});
            const BlockImage base = tbtest::renderBlocks(*scene, rs);
            std::vector<std::vector<std::string>> others = {with({})};  // the defaults
            if (integrator != "lt") others.push_back(with({"light_sampler=uniform"})), others.push_back(with({"light_sampler=spatial"}));
            if (integrator == "bdpt") others.push_back({"light_sampler=uniform", "light_paths=image"});
            if (integrator == "bdpt" || integrator == "lt") others.push_back({"light_paths=image"});
            if (photons) others.push_back(with({"light_paths=image"})), others.push_back(with({"light_paths=power"}));
            for (const auto& params : others) {
                rs.params = params;
                const BlockImage b = tbtest::renderBlocks(*scene, rs);
                EXPECT_EQ(0, std::memcmp(base.image.data(), b.image.data(), base.image.size() * sizeof(float)))
                    << name << " " << describe({integrator, params});
            }
        }
    }
}

// Counter-based randomness survives the tree, the emission pass (bdpt's,
// lt's and the photon mappers') and the spatial cache's cells (built by
// whichever thread gets there first).
TEST(LightChoiceDeterminism, BitIdenticalAcrossThreadCounts) {
    const auto scene = tbtest::loadScene("scene8.geom");
    for (const Config& c : {Config{"pt", {"light_sampler=tree"}}, Config{"bdpt", {"light_paths=image"}}, Config{"lt", {"light_paths=image"}},
                            Config{"pt", {"light_sampler=spatial"}}, Config{"bdpt", {"light_sampler=spatial"}},
                            Config{"pm", {"light_sampler=spatial", "light_paths=image", "photons=2000"}},
                            Config{"ppm", {"light_paths=image", "photons_per_pass=2000"}},
                            Config{"vpm", {"light_sampler=spatial", "light_paths=image", "photons=2000"}}}) {
        std::vector<float> first;
        for (int threads : {1, 2}) {
            RenderSpec rs;
            rs.integrator = c.integrator;
            rs.params = c.params;
            rs.width = 40, rs.height = 30, rs.spp = 3, rs.threads = threads;
            const BlockImage b = tbtest::renderBlocks(*scene, rs);
            if (first.empty()) first = b.image;
            else EXPECT_EQ(0, std::memcmp(first.data(), b.image.data(), first.size() * sizeof(float))) << describe(c);
        }
    }
}

// The spatial cache uses visibility: on the floor under a fixture of scene9,
// that fixture gets more than half the probability (the tree gives it more
// than a fifth, power 1 / 100), and every light keeps at least alpha times
// its power share. A cell is a function of its index: cells built by two
// threads in opposite orders equal those of a serial build, bit for bit.
TEST(SpatialCache, FollowsVisibilityAndKeepsEveryLight) {
    const auto scene = tbtest::loadScene("scene9.geom");
    const tb::LightSampler spatial(*scene, tb::LightSamplerKind::Spatial);
    ASSERT_NE(spatial.cache(), nullptr);
    const int L = scene->lightCount();
    for (int l = 0; l < L; l += 11) {
        const tb::Primitive& q = scene->primitive(scene->lightPrim(l));
        const tb::Vec3 c = (q.v[0] + q.v[2]) * 0.5f;
        const tb::Vec3 floor{c.x + 0.4f, 0.0f, c.z - 0.3f};
        EXPECT_GT(spatial.pmf(floor, {0, 1, 0}, l), 0.5f) << "light " << l;
        double sum = 0;
        for (int k = 0; k < L; ++k) {
            const float p = spatial.pmf(floor, {0, 1, 0}, k);
            EXPECT_GE(p, tb::SpatialLightCache::kAlpha * scene->lightPickPmf(scene->lightPrim(k)) * 0.999f) << k;
            sum += p;
        }
        EXPECT_NEAR(sum, 1.0, 1e-5);
    }
    const auto points = shadingPoints(*scene, 200);
    const tb::SpatialLightCache serial(*scene), racing(*scene);
    std::thread a([&] { for (const ShadingPoint& sp : points) (void)racing.pmf(sp.p, 0); });
    std::thread b([&] { for (auto it = points.rbegin(); it != points.rend(); ++it) (void)racing.pmf(it->p, 0); });
    a.join(), b.join();
    std::set<int> cells;
    for (const ShadingPoint& sp : points) cells.insert(serial.cellIndex(sp.p));
    EXPECT_EQ(racing.cellsBuilt(), int(cells.size())) << "a cell was published twice";
    for (const ShadingPoint& sp : points)
        for (int l = 0; l < L; l += 3) {
            const float x = serial.pmf(sp.p, l), y = racing.pmf(sp.p, l);
            EXPECT_EQ(0, std::memcmp(&x, &y, sizeof x)) << "light " << l;
        }
}

// Past kMaxLights luminaires the spatial cache's dense cells would cost
// 2.6 kB N^2 in the worst case: the sampler takes the tree instead and says so.
TEST(SpatialCache, ManyLightsFallBackToTheTree) {
    std::string text;
    const int n = tb::SpatialLightCache::kMaxLights + 1;
    for (int i = 0; i < n; ++i) {
        const float x = float(i % 17), z = float(i / 17);
        text += "q " + std::to_string(x) + " 3 " + std::to_string(z) + "  " + std::to_string(x + 0.5f) + " 3 " +
                std::to_string(z) + "  " + std::to_string(x + 0.5f) + " 3 " + std::to_string(z + 0.5f) + "  " +
                std::to_string(x) + " 3 " + std::to_string(z + 0.5f) + "  l 0.5 1\n";
    }
    text += "q -1 0 -1  -1 0 20  20 0 20  20 0 -1  d 0.5\n";
    const auto scene = tbtest::loadScene(text, true);
    ASSERT_EQ(scene->lightCount(), n);
    EXPECT_EQ(tb::LightSampler(*scene, tb::LightSamplerKind::Spatial).kind(), tb::LightSamplerKind::Tree);
}

// The grid covers the whole box even where the even-spacing rule would want
// more than 1024 cells along one axis: a 2 km corridor with two fixtures.
TEST(SpatialCache, GridCoversAnElongatedScene) {
    const std::string text =
        "q 0 0 0  0 0 1  2000 0 1  2000 0 0  d 0.5\n"
        "q 0 1 0  1 1 0  1 1 1  0 1 1  l 0.5 1\n"
        "q 1999 1 0  2000 1 0  2000 1 1  1999 1 1  l 0.5 1\n";
    const auto scene = tbtest::loadScene(text, true);
    const tb::SpatialLightCache cache(*scene);
    EXPECT_GE(cache.cellSize() * 1024, 2000.0f);
    const int first = cache.cellIndex({0.5f, 0.5f, 0.5f}), last = cache.cellIndex({1999.5f, 0.5f, 0.5f});
    EXPECT_NE(first, last);
    EXPECT_GT(cache.pmf({0.5f, 0.5f, 0.5f}, 0), 0.9f);  // the fixture overhead, not the one 2 km away
    EXPECT_GT(cache.pmf({1999.5f, 0.5f, 0.5f}, 1), 0.9f);
}

TEST(LightChoiceParams, UnknownValuesAreErrors) {
    for (const char* integrator : {"pt", "bdpt", "pm", "vpm"}) {
        try {
            tb::makeIntegrator(integrator, tb::ParamMap::fromStrings({"light_sampler=bvh"}));
            ADD_FAILURE() << integrator << " accepted light_sampler=bvh";
        } catch (const tb::ParamError& e) {
            EXPECT_NE(std::string(e.what()).find("expected power, uniform, tree or spatial, got 'bvh'"), std::string::npos)
                << integrator << ": " << e.what();
        }
    }
    EXPECT_THROW(tb::makeIntegrator("bdpt", tb::ParamMap::fromStrings({"light_paths=photons"})), tb::ParamError);
    EXPECT_THROW(tb::makeIntegrator("lt", tb::ParamMap::fromStrings({"light_paths=tree"})), tb::ParamError);
    for (const char* integrator : {"pm", "ppm", "vpm"}) {
        try {
            tb::makeIntegrator(integrator, tb::ParamMap::fromStrings({"light_paths=camera"}));
            ADD_FAILURE() << integrator << " accepted light_paths=camera";
        } catch (const tb::ParamError& e) {
            EXPECT_NE(std::string(e.what()).find("'light_paths': expected power or image, got 'camera'"), std::string::npos)
                << integrator << ": " << e.what();
        }
    }
}

// The image-driven emission distribution of scene10 puts its mass on the few
// rooms the camera sees, and keeps every light possible (the power floor).
TEST(ImageEmission, ConcentratesOnVisibleRoomsAndKeepsEveryLight) {
    const auto scene = tbtest::loadScene("scene10.geom");
    const auto emission = tbtest::imageEmission(*scene);
    const tb::EmissionDistribution& e = *emission;
    ASSERT_EQ(e.kind(), tb::EmissionKind::Image);
    double sum = 0;
    for (int l = 0; l < scene->lightCount(); ++l) {
        EXPECT_GE(e.pmf(l), 0.1f * scene->lightPickPmf(scene->lightPrim(l)) * 0.999f) << l;
        sum += e.pmf(l);
    }
    EXPECT_NEAR(sum, 1.0, 1e-4);
    EXPECT_LE(e.lightsHolding(0.8), 10);
}

// The distribution the photons and light subpaths leave by, on scene10
// (100 luminaires, the camera in one room): every luminaire keeps at least
// the floor (0.1) times its power share, the pmf sums to 1, pdfA is pmf / area,
// and an emitted particle's weight Le pi / pdfA (emitted_ray.h) has
// expectation the total power sum pi A Le, and, counted for luminaire l
// alone, its power pi A_l Le_l: within 4 sigma for the total and the
// Bonferroni z (alpha 1e-3 over the 100 luminaires) for each, sigma from the
// sample variance of 400000 emissions drawn from Rng(kSeed, 0xE3, i).
TEST(ImageEmission, KeepsTheFloorAndEmitsEachLuminairesPower) {
    const auto scene = tbtest::loadScene("scene10.geom");
    const auto emission = tbtest::imageEmission(*scene);
    const tb::EmissionDistribution& e = *emission;
    ASSERT_EQ(e.kind(), tb::EmissionKind::Image);
    ASSERT_LE(e.lightsHolding(0.8), 10) << "the estimate did not concentrate: the test would not tell image from power";
    const int L = scene->lightCount();
    double sum = 0;
    for (int l = 0; l < L; ++l) {
        const int prim = scene->lightPrim(l);
        EXPECT_GE(e.pmf(l), 0.1 * scene->lightPickPmf(prim) * (1 - 1e-5)) << "luminaire " << l;
        EXPECT_NEAR(e.pdfA(prim), e.pmf(l) / scene->primitive(prim).area, 1e-6 * e.pdfA(prim)) << "luminaire " << l;
        sum += e.pmf(l);
    }
    EXPECT_NEAR(sum, 1.0, 1e-5);
    EXPECT_GE(e.leastPowerShareRatio(), 0.1 * (1 - 1e-5));
    const int64_t n = 400000;
    std::vector<double> s1(L, 0.0), s2(L, 0.0);
    for (int64_t i = 0; i < n; ++i) {
        tb::Rng rng(kSeed, 0xE3, uint64_t(i));
        const float uL = rng.uniform(), u0 = rng.uniform(), u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
        const tb::EmittedRay r = tb::sampleEmittedRay(*scene, &e, uL, {u0, u1}, {u2, u3});
        ASSERT_GT(r.lp.pdfA, 0);
        const double w = r.weight<double>();
        const int l = scene->lightIndex(r.lp.prim);
        s1[size_t(l)] += w, s2[size_t(l)] += w * w;
    }
    // Per luminaire, X_i = w_i [l_i = l]: mean s1 / n, variance (s2 - s1^2 / n) / (n - 1).
    auto check = [&](double a1, double a2, double expected, double z, const std::string& what) {
        const double mean = a1 / double(n), se = std::sqrt(std::max(0.0, a2 - a1 * a1 / double(n)) / double(n - 1) / double(n));
        EXPECT_LE(std::fabs(mean - expected), z * se) << what << ": " << mean << " expected " << expected << " se " << se;
    };
    const double zLight = tbtest::bonferroniZ(kAlpha, L);
    double t1 = 0, t2 = 0;  // the total: X_i = w_i
    for (int l = 0; l < L; ++l) {
        const tb::Primitive& q = scene->primitive(scene->lightPrim(l));
        check(s1[size_t(l)], s2[size_t(l)], tb::kPi * double(q.area) * q.material.Le, zLight, "luminaire " + std::to_string(l));
        t1 += s1[size_t(l)], t2 += s2[size_t(l)];
    }
    check(t1, t2, scene->totalLightPower(), 4, "total power");
}

// The photon mappers' target counts only the light sampled beyond the
// visible point: with one level of reflection there is none, so the
// distribution stays power, while the light subpaths' target sees the
// direct light (scene10, 4096 paths, seed 1).
TEST(ImageEmission, IndirectTargetCountsOnlyLightBeyondTheVisiblePoint) {
    const auto scene = tbtest::loadScene("scene10.geom");
    const tb::Camera camera(tb::CameraParams{}, 64, 48);
    const tb::LightSampler tree(*scene, tb::LightSamplerKind::Tree);
    for (int N : {1, 5}) {
        const tb::RenderContext ctx{*scene, camera, N, {}, 1};
        const auto all = tb::imageDrivenEmission(ctx, tree, 4096, 0.1f, tb::ImageTarget::AllLight);
        const auto indirect = tb::imageDrivenEmission(ctx, tree, 4096, 0.1f, tb::ImageTarget::IndirectLight);
        EXPECT_EQ(all->kind(), tb::EmissionKind::Image) << N;
        EXPECT_EQ(indirect->kind(), N == 1 ? tb::EmissionKind::Power : tb::EmissionKind::Image) << N;
        if (N == 1) continue;
        int differ = 0;
        for (int l = 0; l < scene->lightCount(); ++l) differ += all->pmf(l) != indirect->pmf(l);
        EXPECT_GT(differ, 0) << "the target changed nothing";
        EXPECT_LE(indirect->lightsHolding(0.8), 10);
    }
}

// Each family that has light_paths keeps the floor through its own
// constants: in the statistics of a one-pass render of scene10 with
// light_paths=image, every luminaire's probability is >= 0.1 x its power share,
// and the distribution is by image (not power).
TEST(ImageEmission, EveryIntegratorWithLightPathsKeepsThePowerFloor) {
    const auto scene = tbtest::loadScene("scene10.geom");
    const tb::Camera camera(tb::CameraParams{}, 16, 12);
    const tb::RenderContext ctx{*scene, camera, 5, {}, 1};
    for (const std::string integrator : {"bdpt", "lt", "pm", "ppm", "vpm"}) {
        std::vector<std::string> params = {"light_paths=image"};
        if (integrator == "pm" || integrator == "vpm") params.push_back("photons=1000");
        if (integrator == "ppm") params.push_back("photons_per_pass=1000");
        auto it = tb::makeIntegrator(integrator, tb::ParamMap::fromStrings(params));
        tb::RenderSettings settings;
        settings.spp = 1;
        tb::render(ctx, *it, settings);
        tb::IntegratorStats st;
        it->reportStats(st);
        EXPECT_EQ(st.text["light_paths"], "image") << integrator;
        EXPECT_GE(st.numbers["light_paths_least_pmf_over_power_share"], 0.1 * (1 - 1e-5)) << integrator;
        EXPECT_LE(st.numbers["light_paths_lights_for_80_percent"], 10) << integrator;
        EXPECT_NE(it->effects().find("light-paths(image)"), std::string::npos) << integrator << ": " << it->effects();
    }
}

}  // namespace
