// Participating media: the density grid's voxel mapping, the majorant
// grid's bound, delta and ratio tracking against closed-form and numerically
// integrated transmittance, the 'v' syntax and the refusal by integrators
// without media support.
//
// Statistical tests: every estimate is a mean of N i.i.d. samples compared with
// the exact value within z standard errors (estimated from the samples), z the
// two-sided Bonferroni threshold for a family-wise false-alarm rate 1e-4 over
// the kZTests z-tests of this file (z = 4.9). Seed kSeed, one stream per test.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/scene/medium.h"
#include "core/input/parser.h"
#include "core/render/render.h"
#include "core/scene/scene.h"
#include "integrators/registry.h"
#include "tests/test_util.h"

using namespace tb;

namespace {

constexpr uint64_t kSeed = 20261213;
constexpr int kZTests = 64;  // upper bound on the z-tests below
const double kZ = tbtest::bonferroniZ(1e-4, kZTests);

struct MeanSe {
    double mean = 0, se = 0;
};
template <class F>
MeanSe meanOf(int n, F&& f) {
    double s1 = 0, s2 = 0;
    for (int i = 0; i < n; ++i) {
        const double v = f(i);
        s1 += v, s2 += v * v;
    }
    MeanSe r;
    r.mean = s1 / n;
    r.se = std::sqrt(std::max(0.0, (s2 / n - r.mean * r.mean) / (n - 1)));
    return r;
}

// |estimate - exact| <= z se, with a floor for a zero-variance estimator.
void expectZ(const MeanSe& m, double exact, const std::string& what) {
    EXPECT_LE(std::fabs(m.mean - exact), kZ * std::max(m.se, 1e-7)) << what << ": " << m.mean << " vs " << exact << " se " << m.se;
}

MediumDesc constBox(Vec3 lo, Vec3 hi, float sigmaT) {
    MediumDesc d;
    d.lo = lo, d.hi = hi, d.grid = "const", d.sigmaT = sigmaT, d.albedo = 1, d.g = 0;
    return d;
}

// An 8 x 6 x 5 grid of hashed densities in a box of unequal sides.
MediumDesc randomGrid(float sigmaT) {
    MediumDesc d;
    d.lo = {-1, 0, -0.5f}, d.hi = {1, 1.5f, 0.5f};
    d.nx = 8, d.ny = 6, d.nz = 5;
    d.density.resize(8 * 6 * 5);
    Rng rng(kSeed, 999, 0);
    for (auto& v : d.density) v = uint8_t(std::min(255.0f, rng.uniform() * 256));
    for (int i = 0; i < 40; ++i) d.density[size_t(rng.uniform() * 240)] = 0;  // empty voxels too
    d.sigmaT = sigmaT, d.albedo = 1, d.g = 0;
    return d;
}

// Optical depth along o + t d (d unit), t in [0, tMax], by the midpoint rule in double.
double opticalDepth(const Medium& m, Vec3 o, Vec3 d, double tMax, int steps = 200000) {
    double tau = 0;
    const double h = tMax / steps;
    for (int i = 0; i < steps; ++i) {
        const float t = float((i + 0.5) * h);
        tau += m.sigmaT(o + d * t) * h;
    }
    return tau;
}

}  // namespace

TEST(Medium, VoxelCentresAndTrilinearInterpolation) {
    MediumDesc d;
    d.lo = {0, 0, 0}, d.hi = {2, 1, 1};
    d.nx = 2, d.ny = 1, d.nz = 1;
    d.density = {0, 255};
    d.sigmaT = 3;
    const Medium m(d);
    EXPECT_FLOAT_EQ(m.sigmaT({0.5f, 0.5f, 0.5f}), 0);      // centre of voxel 0
    EXPECT_FLOAT_EQ(m.sigmaT({1.5f, 0.5f, 0.5f}), 3);      // centre of voxel 1
    EXPECT_FLOAT_EQ(m.sigmaT({1.0f, 0.5f, 0.5f}), 1.5f);   // halfway
    EXPECT_FLOAT_EQ(m.sigmaT({1.25f, 0.2f, 0.9f}), 2.25f); // linear between centres
    EXPECT_FLOAT_EQ(m.sigmaT({0.1f, 0.5f, 0.5f}), 0);      // clamp-to-edge
    EXPECT_FLOAT_EQ(m.sigmaT({1.9f, 0.5f, 0.5f}), 3);
    EXPECT_FLOAT_EQ(m.sigmaT({2.1f, 0.5f, 0.5f}), 0);      // outside
    // x fastest, then y, then z: voxel (i, j, k) = density[(k ny + j) nx + i].
    MediumDesc e;
    e.lo = {0, 0, 0}, e.hi = {3, 2, 2};
    e.nx = 3, e.ny = 2, e.nz = 2;
    for (int k = 0; k < 2; ++k)
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 3; ++i) e.density.push_back(uint8_t(20 * (i + 3 * j + 6 * k)));
    e.density.erase(e.density.begin());  // the default {255}
    e.sigmaT = 255;
    const Medium me(e);
    for (int k = 0; k < 2; ++k)
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 3; ++i)
                EXPECT_FLOAT_EQ(me.sigmaT({i + 0.5f, j + 0.5f, k + 0.5f}), float(20 * (i + 3 * j + 6 * k))) << i << j << k;
}

// The majorant of a cell bounds sigma_t at every point of the cell (checked at
// 200000 hashed points, corners of cells included), and is tighter than the
// global one on the project's cloud.
TEST(Medium, MajorantGridBoundsExtinction) {
    const Medium m(randomGrid(4), 3);
    ASSERT_EQ(m.majorantRes(0), 3);
    ASSERT_EQ(m.majorantRes(1), 2);
    ASSERT_EQ(m.majorantRes(2), 2);
    Rng rng(kSeed, 1, 0);
    const Vec3 lo = m.lo(), e = m.hi() - m.lo();
    for (int i = 0; i < 200000; ++i) {
        int c[3];
        Vec3 p;
        float q[3];
        for (int a = 0; a < 3; ++a) {
            c[a] = std::min(int(rng.uniform() * m.majorantRes(a)), m.majorantRes(a) - 1);
            float f = rng.uniform();
            if (i % 4 == 0) f = 0;  // on the cell's lower faces
            if (i % 4 == 1) f = 0.999999f;
            q[a] = lo[a] + e[a] * (c[a] + f) / m.majorantRes(a);
        }
        p = {q[0], q[1], q[2]};
        ASSERT_LE(m.sigmaT(p), m.majorantCell(c[0], c[1], c[2]) * (1 + 1e-6f)) << p.x << " " << p.y << " " << p.z;
    }
    const SceneDesc sd = parseSceneText("q -3 0 -3  -3 0 3  3 0 3  3 0 -3  d 0.5\n"
                                        "v -1 1 -1 1 2 1 volume/cloud.64 10 1 0\n",
                                        std::string(TESTBED_SOURCE_DIR) + "/scenes/inline.geom");
    const Medium cloud(sd.media[0]);
    double sum = 0;
    int n = 0;
    for (int z = 0; z < cloud.majorantRes(2); ++z)
        for (int y = 0; y < cloud.majorantRes(1); ++y)
            for (int x = 0; x < cloud.majorantRes(0); ++x) sum += cloud.majorantCell(x, y, z), ++n;
    std::printf("    cloud.64: %d majorant cells, mean majorant %.3f / global %.3f per m\n", n, sum / n, cloud.globalMajorant());
    EXPECT_LT(sum / n, 0.5 * cloud.globalMajorant());
}

// Homogeneous slab: T = exp(-sigma_t d) by ratio and delta tracking, both
// majorant modes; sampleCollision's distance has P(t < s) = 1 - exp(-sigma_t s).
TEST(Medium, HomogeneousSlabTransmittance) {
    const std::vector<Medium> media{Medium(constBox({0, -5, -5}, {1.2f, 5, 5}, 1.5f))};
    const Vec3 o{-1, 0.3f, 0.2f}, d = normalize(Vec3{1, 0.2f, -0.1f});
    const double path = 1.2 / d.x;
    const double exact = std::exp(-1.5 * path);
    const int N = 40000;
    for (MajorantMode mode : {MajorantMode::Grid, MajorantMode::Global}) {
        const std::string tag = mode == MajorantMode::Grid ? " grid" : " global";
        expectZ(meanOf(N, [&](int i) { Rng r(kSeed, 10, i); return transmittanceRatio(media, o, d * 2.0f, 5.0f, r, mode); }), exact,
                "ratio" + tag);
        expectZ(meanOf(N, [&](int i) { Rng r(kSeed, 11, i); return transmittanceDelta(media, o, d * 2.0f, 5.0f, r, mode); }), exact,
                "delta" + tag);
        for (double s : {0.3, 0.8}) {
            const double tEnter = 1 / d.x;
            expectZ(meanOf(N, [&](int i) {
                        Rng r(kSeed, 12, i);
                        const auto c = sampleCollision(media, {o, d, INFINITY}, INFINITY, r, mode);
                        return c && c->t < tEnter + s * path ? 1.0 : 0.0;
                    }),
                    1 - std::exp(-1.5 * s * path), "collision cdf" + tag);
        }
    }
}

// Heterogeneous grid: ratio tracking, delta tracking and delta-tracked
// collisions against exp(-tau), tau the fine midpoint integral of the trilinear
// density, for four rays (through, grazing, starting inside, axis-parallel),
// both majorant modes; the two modes also agree with each other.
TEST(Medium, HeterogeneousGridTransmittance) {
    const std::vector<Medium> media{Medium(randomGrid(3), 3)};
    struct R {
        Vec3 o, d;
        float tMax;
    };
    const R rays[] = {{{-2, 0.2f, -0.3f}, normalize(Vec3{1, 0.35f, 0.15f}), 10},
                      {{-1.5f, 1.4f, 0.45f}, normalize(Vec3{1, -0.05f, -0.02f}), 10},
                      {{0.1f, 0.7f, 0.0f}, normalize(Vec3{-0.3f, 0.5f, 0.4f}), 0.6f},
                      {{-2, 0.75f, 0.1f}, {1, 0, 0}, 10}};
    const int N = 30000;
    int ri = 0;
    for (const R& ray : rays) {
        const double tau = opticalDepth(media[0], ray.o, ray.d, std::min(ray.tMax, 6.0f));
        const double exact = std::exp(-tau);
        std::printf("    ray %d: tau %.4f, T %.5f\n", ri, tau, exact);
        MeanSe byMode[2];
        for (MajorantMode mode : {MajorantMode::Grid, MajorantMode::Global}) {
            const std::string tag = std::string(mode == MajorantMode::Grid ? " grid" : " global") + " ray " + std::to_string(ri);
            const uint64_t st = 100 + 10 * ri + (mode == MajorantMode::Grid ? 0 : 5);
            const MeanSe ratio =
                meanOf(N, [&](int i) { Rng r(kSeed, st, i); return transmittanceRatio(media, ray.o, ray.d, ray.tMax, r, mode); });
            expectZ(ratio, exact, "ratio" + tag);
            byMode[mode == MajorantMode::Grid ? 0 : 1] = ratio;
            expectZ(meanOf(N, [&](int i) { Rng r(kSeed, st + 1, i); return transmittanceDelta(media, ray.o, ray.d, ray.tMax, r, mode); }),
                    exact, "delta" + tag);
            expectZ(meanOf(N, [&](int i) {
                        Rng r(kSeed, st + 2, i);
                        return sampleCollision(media, {ray.o, ray.d, ray.tMax}, ray.tMax, r, mode) ? 0.0 : 1.0;
                    }),
                    exact, "collision escape" + tag);
        }
        const double diff = byMode[0].mean - byMode[1].mean;
        EXPECT_LE(std::fabs(diff), kZ * std::hypot(byMode[0].se, byMode[1].se)) << "grid vs global ray " << ri;
        ++ri;
    }
}

TEST(Medium, MediumsAlongARayInOrder) {
    // Two touching boxes of different density: T multiplies.
    const std::vector<Medium> media{Medium(constBox({1, -1, -1}, {2, 1, 1}, 0.7f)), Medium(constBox({0, -1, -1}, {1, 1, 1}, 0.4f))};
    const double exact = std::exp(-(0.7 + 0.4));
    expectZ(meanOf(30000, [&](int i) { Rng r(kSeed, 200, i); return transmittanceRatio(media, {-1, 0, 0}, {1, 0, 0}, 10, r); }), exact,
            "two boxes ratio");
    // The first collision is in the nearer box with probability 1 - exp(-0.4).
    expectZ(meanOf(30000, [&](int i) {
                Rng r(kSeed, 201, i);
                const auto c = sampleCollision(media, {{-1, 0, 0}, {1, 0, 0}, INFINITY}, INFINITY, r);
                return c && c->p.x < 1 ? 1.0 : 0.0;
            }),
            1 - std::exp(-0.4), "two boxes first collision");
}

// ---------------------------------------------------------------- syntax

namespace {
std::string errorOf(const std::string& text, const std::string& file = "m.geom") {
    try {
        parseSceneText(text, file);
    } catch (const ParseError& e) {
        return e.what();
    }
    return "";
}
const char* kFloor = "q -3 0 -3  -3 0 3  3 0 3  3 0 -3  d 0.5\n";
}  // namespace

TEST(MediumSyntax, ValidAndInvalidLines) {
    const SceneDesc d = parseSceneText(std::string(kFloor) + "v -1 0.5 -1  1 2 1  const 2.5 0.8 -0.3\n", "m.geom");
    ASSERT_EQ(d.media.size(), 1u);
    EXPECT_EQ(d.media[0].grid, "const");
    EXPECT_EQ(d.media[0].density, std::vector<uint8_t>{255});
    EXPECT_FLOAT_EQ(d.media[0].sigmaT, 2.5f);
    EXPECT_FLOAT_EQ(d.media[0].albedo, 0.8f);
    EXPECT_FLOAT_EQ(d.media[0].g, -0.3f);
    EXPECT_EQ(d.media[0].line, 2);
    const Scene s(d);
    EXPECT_TRUE(s.features().media);
    EXPECT_FALSE(Scene(parseSceneText(kFloor, "m.geom")).features().media);
    struct Bad {
        const char* line;
        const char* message;
    };
    const Bad bad[] = {
        {"v -1 0 -1 1 2 1 const 1 1.5 0", "m.geom:2: ALBEDO must be in [0, 1]"},
        {"v -1 0 -1 1 2 1 const 1 0.5 1", "m.geom:2: Henyey-Greenstein G must be in (-1, 1)"},
        {"v -1 0 -1 1 2 1 const 1 0.5 -1", "m.geom:2: Henyey-Greenstein G must be in (-1, 1)"},
        {"v -1 0 -1 1 2 1 const -1 0.5 0", "m.geom:2: SIGMA_T must be >= 0"},
        {"v 1 0 -1 1 2 1 const 1 0.5 0", "m.geom:2: volume box needs x0 < x1"},
        {"v -1 0 -1 1 2 const 1 0.5 0", "m.geom:2: volume 'v' needs 6 numbers, got 5"},
        {"v -1 0 -1 1 2 1", "m.geom:2: volume 'v' needs a GRID"},
        {"v -1 0 -1 1 2 1 const 1 0.5", "m.geom:2: volume 'v' after GRID (SIGMA_T ALBEDO G) needs 3 numbers, got 2"},
        {"v -1 0 -1 1 2 1 const 1 0.5 0 7", "m.geom:2: volume 'v' after GRID (SIGMA_T ALBEDO G) needs 3 numbers, got 4"},
        {"v -1 0 -1 1 2 1 const 1 0.5 0 x", "m.geom:2: unexpected 'x' after G"},
        {"v -1 0 -1 1 2 1 nosuch.cloud 1 0.5 0", "m.geom:2: volume grid: "},
    };
    for (const Bad& b : bad) {
        const std::string e = errorOf(std::string(kFloor) + b.line + "\n");
        EXPECT_EQ(e.rfind(b.message, 0), 0u) << b.line << " gave: " << e;
    }
    // Overlapping boxes are refused; touching ones are fine.
    const std::string two = std::string(kFloor) + "v -1 0 -1 1 2 1 const 1 0.5 0\n";
    EXPECT_EQ(errorOf(two + "v 0.5 1 0.5 3 3 3 const 1 0.5 0\n").rfind("m.geom:3: volume box overlaps the one on line 2", 0), 0u);
    EXPECT_EQ(errorOf(two + "v 1 0 -1 3 2 1 const 1 0.5 0\n"), "");
}

namespace {
std::string cloudBytes(uint32_t nx, uint32_t ny, uint32_t nz, size_t payload) {
    std::string b(12, '\0');
    const uint32_t dims[3] = {nx, ny, nz};
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 4; ++k) b[4 * i + k] = char((dims[i] >> (8 * k)) & 0xff);
    for (size_t i = 0; i < payload; ++i) b += char(uint8_t(i * 7));
    return b;
}
}  // namespace

// A cloud file next to the scene, relative path, x-fastest voxels; truncated
// and oversized files are refused naming the scene file and line.
TEST(MediumSyntax, CloudFileRelativeToTheScene) {
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / ("tb_medium_test_" + std::to_string(::getpid()));
    fs::create_directories(dir / "vol");
    auto write = [&](const std::string& name, const std::string& bytes) {
        std::ofstream(dir / name, std::ios::binary) << bytes;
    };
    write("vol/ok.cloud", cloudBytes(3, 2, 2, 12));
    write("vol/short.cloud", cloudBytes(4, 4, 4, 63));
    write("vol/long.cloud", cloudBytes(4, 4, 4, 65));
    const std::string scene = (dir / "s.geom").string();
    auto parse = [&](const std::string& grid) { return parseSceneText(std::string(kFloor) + "v 0 0 0 3 2 2 " + grid + " 255 1 0\n", scene); };
    const SceneDesc d = parse("vol/ok.cloud");
    ASSERT_EQ(d.media.size(), 1u);
    const Medium m(d.media[0]);
    for (int k = 0; k < 2; ++k)
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 3; ++i)
                EXPECT_FLOAT_EQ(m.sigmaT({i + 0.5f, j + 0.5f, k + 0.5f}), float(uint8_t(((k * 2 + j) * 3 + i) * 7)));
    for (const char* f : {"vol/short.cloud", "vol/long.cloud"}) {
        std::string e;
        try {
            parse(f);
        } catch (const ParseError& x) {
            e = x.what();
        }
        EXPECT_EQ(e.rfind(scene + ":2: volume grid: ", 0), 0u) << e;
        EXPECT_NE(e.find("expected 12 + 4 x 4 x 4"), std::string::npos) << e;
    }
    fs::remove_all(dir);
}

// Integrators without media support refuse a scene with a 'v' line, naming
// the ones that do: those whose registry entry has the media capability.
TEST(MediumSyntax, IntegratorsWithoutMediaRefuse) {
    const auto scene = tbtest::loadScene(std::string(kFloor) + "v -1 0.5 -1 1 2 1 const 1 1 0\n", true);
    std::string supported;
    for (const IntegratorInfo& info : integratorRegistry())
        if (info.caps.media) supported += (supported.empty() ? "" : ", ") + info.name;
    EXPECT_EQ(supported, "bdpt, pt, lt, vpm, vcm, bpm, pssmlt, mmlt");
    for (const IntegratorInfo& info : integratorRegistry()) {
        std::string e;
        try {
            requireSupport(info.name, *scene);
        } catch (const std::runtime_error& x) {
            e = x.what();
        }
        if (info.caps.media) {
            EXPECT_EQ(e, "") << info.name;
            continue;
        }
        EXPECT_NE(e.find("integrator '" + info.name + "' does not handle participating media"), std::string::npos) << e;
        EXPECT_NE(e.find("integrators that do: " + supported), std::string::npos) << e;
    }
}

// ---------------------------------------------------------------- integrators

namespace {
// scene0's closed furnace (every surface l 0.5 0.25) with a box of purely
// scattering medium (albedo 1, forward-scattering g = 0.5, optical depth 2.4
// across): the medium neither absorbs nor emits, so radiance stays 0.5 everywhere.
const std::string kMediumFurnace = std::string(tbtest::kFurnaceRoom) + "v -2 0.4 -2  2 2.6 2  const 0.6 1 0.5\n";
}  // namespace

// pt: unbiased, so every 6 x 6 block within the Bonferroni z (family-wise 1e-3)
// of 0.5, with standard errors from 48 passes (seed 7). Russian roulette ends
// the paths (unbiased); max-bounces 1000 truncates at most 0.5 * 0.5^(surface
// events in 1000), negligible. Both majorant modes.
TEST(MediumIntegrators, PtFurnaceStaysAtHalf) {
    const auto scene = tbtest::loadScene(kMediumFurnace, true);
    for (const char* maj : {"majorant=grid", "majorant=global"}) {
        tbtest::RenderSpec rs;
        rs.integrator = "pt";
        rs.params = {"rr=true", maj};
        rs.maxBounces = 1000;
        rs.spp = 48;
        const tbtest::BlockImage b = tbtest::renderBlocks(*scene, rs);
        int m = 0;
        for (int p : b.pixels) m += p > 0;
        const double z = tbtest::bonferroniZ(1e-3, m);
        ASSERT_LT(b.imageStderr, 0.005) << "too noisy to see a 1% bias";
        for (size_t k = 0; k < b.mean.size(); ++k)
            EXPECT_LE(std::fabs(b.mean[k] - 0.5), z * b.stderr_[k]) << maj << " block " << k << " mean " << b.mean[k];
        std::printf("    %s: image mean %.5f +- %.5f\n", maj, b.imageMean, b.imageStderr);
        EXPECT_LE(std::fabs(b.imageMean - 0.5), 4 * b.imageStderr) << maj << " image " << b.imageMean;
        EXPECT_EQ(b.stats.counters.invalidSamples, 0u);
    }
}

// Scenes without a medium: forcing pt's media path on (ForcedEffects::media,
// no medium to track) gives the bit-identical image, so the media code changes
// nothing there; with media off the template compiles it out.
TEST(MediumIntegrators, PtWithoutMediaIsBitIdentical) {
    for (int i = 0; i <= 10; ++i) {
        const auto scene = tbtest::loadScene("scene" + std::to_string(i) + ".geom");
        tbtest::RenderSpec rs;
        rs.width = 24, rs.height = 18, rs.spp = 2;
        const auto a = tbtest::renderBlocks(*scene, rs);
        rs.forced.media = true;
        const auto b = tbtest::renderBlocks(*scene, rs);
        EXPECT_EQ(a.image, b.image) << "scene" << i;
    }
}

// Seen from outside, the closed room of cloud.geom is exactly black for
// every integrator with media: light that scatters in the cloud, or a
// connection through it, must not leak through the walls' edges. The camera
// looks at a room corner from outside with rays grazing the walls (as
// integrator_test's NoLightLeaksOutOfClosedRooms); 40 x 30 pixels, 8 passes.
TEST(MediumIntegrators, NoLightLeaksOutOfTheCloudRoom) {
    const auto scene = tbtest::loadScene("cloud.geom");
    const tb::Camera camera({{4.5f, 1.5f, -4.5f}, {3.0f, 1.5f, -3.0f}, {0, 1, 0}, 40}, 40, 30);
    ASSERT_TRUE(scene->intersect(camera.generateRay(20, 15)).has_value()) << "the view must see the room";
    for (const IntegratorInfo& info : integratorRegistry()) {
        if (!info.caps.media) continue;
        const tb::RenderContext ctx{*scene, camera, 5, {}, 3};
        auto integrator = tb::makeIntegrator(info.name, tb::ParamMap::fromStrings({}));
        tb::RenderSettings settings;
        settings.spp = 8;
        const auto out = tb::render(ctx, *integrator, settings);
        double maxv = 0;
        for (float x : out.film.image(0, out.stats.spp)) maxv = std::max(maxv, double(x));
        EXPECT_EQ(maxv, 0.0) << info.name << ": light leaked outside the room";
    }
}

// No NaN, Inf or negative pixel on the three cloud scenes, for pt and vpm
// (both estimators), and the image is bit-identical for 1, 2 and 3 threads.
TEST(MediumIntegrators, CloudScenesValidAndThreadIndependent) {
    struct Case {
        std::string integrator;
        std::vector<std::string> params;
        tb::SamplerKind sampler = tb::SamplerKind::Independent;
    };
    const Case cases[] = {{"pt", {}},
                          {"vpm", {"photons=4000", "volume_photons=4000"}},
                          {"vpm", {"photons=4000", "volume_photons=4000", "estimator=march", "step=0.1"}},
                          {"bdpt", {}},
                          {"bdpt", {"strategies=true", "mis=power"}, tb::SamplerKind::Sobol},
                          {"lt", {}},
                          {"lt", {"emission=footprint"}, tb::SamplerKind::Sobol},
                          {"vcm", {}},
                          {"vcm", {"merge=all", "merge_choice=always", "index=flann"}, tb::SamplerKind::Sobol},
                          {"bpm", {"merge=all"}},
                          {"mmlt", {"chains=256"}}};
    for (const char* name : {"cloud.geom", "cloud64.geom", "cloud_small.geom"}) {
        const auto scene = tbtest::loadScene(name);
        for (const Case& c : cases) {
            std::string what = std::string(name) + " " + c.integrator;
            for (const std::string& p : c.params) what += " " + p;
            SCOPED_TRACE(what + " " + tb::samplerName(c.sampler));
            std::vector<float> first;
            for (int threads : {1, 2, 3}) {
                tbtest::RenderSpec rs;
                rs.integrator = c.integrator;
                rs.params = c.params;
                rs.width = 24, rs.height = 18, rs.spp = 2, rs.threads = threads;
                rs.sampler = c.sampler;
                const auto b = tbtest::renderBlocks(*scene, rs);
                EXPECT_EQ(b.stats.counters.invalidSamples, 0u);
                for (float v : b.image) ASSERT_TRUE(std::isfinite(v) && v >= 0) << v;
                if (threads == 1) {
                    first = b.image;
                    EXPECT_GT(b.imageMean, 0.0);
                } else {
                    EXPECT_EQ(b.image, first) << threads << " threads";
                }
                if (std::string(name) != "cloud.geom") break;  // thread counts on cloud.geom only
            }
        }
    }
}

// bdpt and lt (medium vertices, ratio-tracked connections) in two medium
// furnaces whose walls reflect 0.1 and emit 0.45 (0.45 / (1 - 0.1) = 0.5):
// kMediumFurnace's box, and the half of the room x < 0 filled, whose face at
// x = 0 stands inside the room. Their subpaths have no Russian roulette, so
// --max-bounces 12 truncates; pt (rr=true, 24 x 18, 20000 passes) measured
// 0.49985 and 0.49973 at 12 bounces against 0.49993 and 0.49994 at 64, so
// the truncation is at most 4e-4 and the blocks are held to the Bonferroni z
// (family-wise 1e-3; seed 7, 64 passes, lt 256) plus that. lt with emission=light is
// unbiased here (no delta surfaces); bdpt in its default and with the power
// heuristic and the veach two-vertex weights.
namespace {
std::string dimFurnaceRoom() {
    std::string room;
    for (const char* q : {"q -3 0 -3  -3 0 3  3 0 3  3 0 -3", "q -3 3 -3  3 3 -3  3 3 3  -3 3 3",
                          "q -3 0 -3  3 0 -3  3 3 -3  -3 3 -3", "q -3 0 3  -3 3 3  3 3 3  3 0 3",
                          "q -3 0 -3  -3 3 -3  -3 3 3  -3 0 3", "q 3 0 -3  3 0 3  3 3 3  3 3 -3"})
        room += std::string(q) + "  l 0.1 0.45\n";
    return room;
}
const char* const kFullBox = "v -2 0.4 -2  2 2.6 2  const 0.6 1 0.5\n";
const char* const kHalfBox = "v -3 0 -3  0 3 3  const 0.6 1 0.5\n";
constexpr double kTruncationAt12 = 4e-4;

// The dim furnace with `box` rendered by each of `cases` (integrator, then
// --param values) at max-bounces 12, 24 x 18 pixels, seed 7: every block
// within the Bonferroni z (family-wise 1e-3) of 0.5 plus `allowance` (bias
// bound and truncation), the image within 4 sigma plus the same.
void expectDimFurnace(const char* box, const std::vector<std::vector<std::string>>& cases, const std::vector<std::string>& extra,
                      int block, int spp, int ltSpp, double allowance) {
    const auto scene = tbtest::loadScene(dimFurnaceRoom() + box, true);
    for (const std::vector<std::string>& c : cases) {
        tbtest::RenderSpec rs;
        rs.integrator = c[0];
        rs.params.assign(c.begin() + 1, c.end());
        rs.params.insert(rs.params.end(), extra.begin(), extra.end());
        rs.maxBounces = 12;
        rs.width = 24, rs.height = 18, rs.block = block, rs.spp = c[0] == "lt" ? ltSpp : spp;
        const tbtest::BlockImage b = tbtest::renderBlocks(*scene, rs);
        std::string what = std::string(box).substr(0, 12);
        for (const std::string& p : c) what += " " + p;
        int m = 0;
        for (int p : b.pixels) m += p > 0;
        const double z = tbtest::bonferroniZ(1e-3, m);
        ASSERT_LT(b.imageStderr, 0.005) << what << ": too noisy to see a 1% bias";
        double worst = 0;
        for (size_t k = 0; k < b.mean.size(); ++k) {
            worst = std::max(worst, std::fabs(b.mean[k] - 0.5) / b.stderr_[k]);
            EXPECT_LE(std::fabs(b.mean[k] - 0.5), z * b.stderr_[k] + allowance) << what << " block " << k << " mean " << b.mean[k];
        }
        std::printf("    %s: image mean %.5f +- %.5f, worst block z %.2f (bound %.2f + %.4f)\n", what.c_str(), b.imageMean,
                    b.imageStderr, worst, z, allowance);
        EXPECT_LE(std::fabs(b.imageMean - 0.5), 4 * b.imageStderr + allowance) << what << " image " << b.imageMean;
        EXPECT_EQ(b.stats.counters.invalidSamples, 0u);
    }
}

// Every block of `b` within the Bonferroni z (family-wise 1e-3) of the two
// standard errors combined of `ref`'s, plus relAllow x ref's block + absAllow;
// the image means within 4 sigma + imageRelAllow x ref's. Prints the worst block.
void expectBlocksAgree(const tbtest::BlockImage& b, const tbtest::BlockImage& ref, double relAllow, double absAllow,
                       double imageRelAllow, const std::string& what) {
    int m = 0;
    for (int p : b.pixels) m += p > 0;
    const double z = tbtest::bonferroniZ(1e-3, m);
    double worst = 0;
    for (size_t k = 0; k < b.mean.size(); ++k) {
        const double se = std::hypot(b.stderr_[k], ref.stderr_[k]);
        worst = std::max(worst, std::fabs(b.mean[k] - ref.mean[k]) / se);
        EXPECT_LE(std::fabs(b.mean[k] - ref.mean[k]), z * se + relAllow * ref.mean[k] + absAllow)
            << what << " block " << k << ": " << b.mean[k] << " against " << ref.mean[k] << " se " << se;
    }
    std::printf("    %s: %.5f +- %.5f against %.5f +- %.5f; worst block z %.2f (bound %.2f + %.3g of the block + %.3g)\n",
                what.c_str(), b.imageMean, b.imageStderr, ref.imageMean, ref.imageStderr, worst, z, relAllow, absAllow);
    EXPECT_LE(std::fabs(b.imageMean - ref.imageMean), 4 * std::hypot(b.imageStderr, ref.imageStderr) + imageRelAllow * ref.imageMean)
        << what;
}
}  // namespace

TEST(MediumIntegrators, BidirectionalFurnacesStayAtHalf) {
    for (const char* box : {kFullBox, kHalfBox})
        expectDimFurnace(box, {{"bdpt"}, {"bdpt", "mis=power", "emission=veach"}, {"lt"}}, {}, 6, 64, 256, kTruncationAt12);
}

// bdpt and lt against pt on the three cloud scenes, 48 x 36 pixels in 6 x 6
// blocks (seed 7; pt 256 passes, bdpt 64, lt 256): all three are unbiased
// there (no delta surfaces), so every block is held to the Bonferroni z
// (family-wise 1e-3 per comparison) of the two standard errors combined,
// with no allowance; the image means to 4 sigma. And bdpt against lt the same way.
TEST(MediumIntegrators, BidirectionalAgreesWithPtOnClouds) {
    for (const char* name : {"cloud.geom", "cloud_small.geom", "cloud64.geom"}) {
        const auto scene = tbtest::loadScene(name);
        tbtest::RenderSpec rs;
        rs.spp = 256;
        const auto ref = tbtest::renderBlocks(*scene, rs);
        tbtest::BlockImage bdpt, lt;
        for (const char* integrator : {"bdpt", "lt"}) {
            rs.integrator = integrator;
            rs.spp = std::string(integrator) == "lt" ? 256 : 64;
            const auto b = tbtest::renderBlocks(*scene, rs);
            expectBlocksAgree(b, ref, 0, 0, 0, std::string(name) + " " + integrator + " against pt");
            EXPECT_EQ(b.stats.counters.invalidSamples, 0u);
            (rs.integrator == "bdpt" ? bdpt : lt) = b;
        }
        // bdpt against lt: on cloud_small pt's error is ~50x theirs, so this is where a bias would show.
        expectBlocksAgree(bdpt, lt, 0, 0, 0, std::string(name) + " bdpt against lt");
    }
}

// vpm in the medium furnace (seed 7, 32 passes). Its estimates without photons
// (emission, light-sampled direct light at surfaces and in the medium) are
// unbiased; the photon estimates lose weight where the kernel reaches past
// the support of the photons: a surface disc past a quad's edge (pm's bound in
// integrator_test: 2 / (3 pi) of the surface photon term on average over the
// band, here r = 0.15 m), and the volume sphere past a face of the medium's
// box: at distance s < r from the face the sphere loses the cap beyond it,
// (1 - s/r)^2 (2 + s/r) / 4 of its volume, 3/16 on average over the band. The
// photon terms are at most 0.25 (0.5 less the emission), so the bias is at
// most 0.25 x 3/16 = 0.047 for a block whose points all lie in a band, and
// for the image mean at most 0.25 x (3/16) x (fraction of the box's volume
// within r of its faces, 2 r x 67.2 m^2 / 35.2 m^3 = 0.57 at r = 0.15) = 0.027.
// The consistent variant (radius=shrinking, r_1 = 0.15 m, so every radius is
// within the bound's) is held to the same bound, with the grid's range search.
TEST(MediumIntegrators, VpmFurnaceWithinItsBiasBound) {
    const auto scene = tbtest::loadScene(kMediumFurnace, true);
    for (const char* est : {"estimator=collision", "estimator=march", "radius=shrinking", "estimator=beam"}) {
        tbtest::RenderSpec rs;
        rs.integrator = "vpm";
        rs.params = {"photons=20000", "volume_photons=20000", "max_radius=0.15", est, "step=0.1"};
        if (std::string(est) == "radius=shrinking") rs.params.insert(rs.params.end(), {"initial_radius=0.15", "index=grid"});
        if (std::string(est) == "estimator=beam") rs.params.insert(rs.params.end(), {"radius=shrinking", "initial_radius=0.15"});
        rs.maxBounces = 1000;
        rs.spp = 32;
        const tbtest::BlockImage b = tbtest::renderBlocks(*scene, rs);
        int m = 0;
        for (int p : b.pixels) m += p > 0;
        const double z = tbtest::bonferroniZ(1e-3, m);
        double worst = 0;
        for (size_t k = 0; k < b.mean.size(); ++k) {
            worst = std::max(worst, std::fabs(b.mean[k] - 0.5));
            EXPECT_LE(std::fabs(b.mean[k] - 0.5), z * b.stderr_[k] + 0.047) << est << " block " << k << " mean " << b.mean[k];
        }
        std::printf("    vpm %s: image mean %.5f +- %.5f, worst block |mean - 0.5| %.4f\n", est, b.imageMean, b.imageStderr, worst);
        EXPECT_LE(std::fabs(b.imageMean - 0.5), 4 * b.imageStderr + 0.027) << est;
        EXPECT_EQ(b.stats.counters.invalidSamples, 0u);
    }
}

// vpm's consistent variant loses its bias as the radius shrinks: the beam
// estimate with radius=shrinking (r_1 = 0.05 m, index=grid, 20000 + 20000
// photons per pass, 96 x 72 pixels, seed 11, max-bounces 1000: truncation
// negligible as above) after 256 passes, in the medium furnace and in one
// only half filled with the medium (the box x < 0: its face at x = 0 stands
// inside the room, where the kernel reaches past the medium: the harder
// case). The image mean is within 0.5% of 0.5 in the full furnace and 1% in
// the half-filled one, and its standard error (per-pass values; the passes'
// radii differ, so this is the spread of the mix) is at most a quarter of
// that bound, so that a run at the bound is 4 sigma from an unbiased one and
// the test has the power to see it (measured: -0.20% +- 0.09% and -0.41% +- 0.18% of 0.5;
// at 2048 passes the half-filled one is at -0.045%, with a standard error
// of about 0.06% scaled from the 256-pass one: below 0.5% at 4 sigma; CLI,
// same settings, max-bounces 64). The point estimate's bias at its defaults,
// 2.6% in the full furnace, does not fall with passes (its k-nearest radius
// is the same in every pass).
TEST(MediumIntegrators, VpmShrinkingBeamBiasFallsBelowHalfAPercent) {
    const std::string halfFilled = std::string(tbtest::kFurnaceRoom) + "v -3 0 -3  0 3 3  const 0.6 1 0.5\n";
    for (const std::string* text : {&kMediumFurnace, &halfFilled}) {
        const auto scene = tbtest::loadScene(*text, true);
        tbtest::RenderSpec rs;
        rs.integrator = "vpm";
        rs.params = {"photons=20000", "volume_photons=20000", "radius=shrinking", "initial_radius=0.05", "index=grid", "estimator=beam"};
        rs.maxBounces = 1000;
        rs.width = 96, rs.height = 72, rs.spp = 256, rs.seed = 11;
        const tbtest::BlockImage b = tbtest::renderBlocks(*scene, rs);
        const bool full = text == &kMediumFurnace;
        const std::string what = full ? "medium furnace" : "half-filled furnace";
        std::printf("    vpm beam %s: image mean %.5f +- %.5f (bias %.2f%%)\n", what.c_str(), b.imageMean, b.imageStderr,
                    100 * (b.imageMean - 0.5) / 0.5);
        const double bound = (full ? 0.005 : 0.01) * 0.5;
        EXPECT_LE(b.imageStderr, bound / 4) << what << ": too noisy to see a bias of " << bound;
        EXPECT_LT(std::fabs(b.imageMean - 0.5), bound) << what;
        EXPECT_EQ(b.stats.counters.invalidSamples, 0u);
    }
}

namespace {
// A chain's furnace image (errors from its 32 groups): every block within
// the Bonferroni t (31 degrees of freedom, family-wise 1e-3) of 0.5 plus
// `allowance`, the image within t(6.3e-5) (4 sigma's two-sided tail) plus it.
void expectChainAtHalf(const tbtest::BlockImage& b, double allowance, const char* what) {
    ASSERT_EQ(b.dof, tbtest::kChainGroups - 1);
    int m = 0;
    for (int p : b.pixels) m += p > 0;
    const double t = tbtest::bonferroniT(1e-3, m, b.dof);
    ASSERT_LT(b.imageStderr, 0.005) << what << ": too noisy to see a 1% bias";
    for (size_t k = 0; k < b.mean.size(); ++k)
        EXPECT_LE(std::fabs(b.mean[k] - 0.5), t * b.stderr_[k] + allowance) << what << " block " << k << " mean " << b.mean[k];
    std::printf("    %s: image mean %.5f +- %.5f\n", what, b.imageMean, b.imageStderr);
    EXPECT_LE(std::fabs(b.imageMean - 0.5), tbtest::bonferroniT(6.3e-5, 1, b.dof) * b.imageStderr + allowance) << what << " " << b.imageMean;
    EXPECT_EQ(b.stats.counters.invalidSamples, 0u);
}
}  // namespace

// pssmlt in the same furnace: pt's tracking inside a Markov chain (its
// tracking draws are fresh per proposal: a pseudo-marginal chain, still
// exact). Errors from the 32 independent chain groups (tests/test_util.h),
// thresholds from Student's t with 31 degrees of freedom; 256 passes, seed 7.
TEST(MediumIntegrators, PssmltFurnaceStaysAtHalf) {
    const auto scene = tbtest::loadScene(kMediumFurnace, true);
    tbtest::RenderSpec rs;
    rs.integrator = "pssmlt";
    rs.params = {"rr=true"};
    rs.maxBounces = 1000;
    rs.spp = 256;
    expectChainAtHalf(tbtest::renderBlocks(*scene, rs), 0, "pssmlt");
}

// vcm and bpm in the dim furnaces (max-bounces 12, truncation at most 4e-4)
// with merges everywhere (merge=all; vcm with merge_choice=always), so the
// volume merges carry weight: seed 7, 64 passes, initial_radius=0.02 m. Their
// merges are biased where the kernel reaches past the medium or a quad: a
// ball within r_v of a face of the box loses at most half its volume, and a
// camera ray's medium vertices lie within r_v <= 0.02 m of a face it crosses
// with probability at most 1 - exp(-2 sigma_t r_v) = 2.4% (sigma_t 0.6, in
// and out); the in-scattered radiance is 0.5, so at most 0.5 x 0.5 x 0.024 =
// 0.006; a surface disc past a quad's edge loses at most 3/4 of a photon
// term of at most 0.05 (0.5 less the emission 0.45), 0.0375 for a block all
// in the band, whose share of a 4 x 4-pixel block of 24 x 18 is below 1/4
// (the band is 0.02 m of quads metres wide): 0.0094. Blocks within z se +
// 0.0154 + the truncation, the image within 4 se + 0.0154.
TEST(MediumIntegrators, VcmAndBpmFurnacesWithinTheirBiasBound) {
    const double bound = 0.006 + 0.0094;
    for (const char* box : {kFullBox, kHalfBox})
        expectDimFurnace(box, {{"vcm", "merge=all", "merge_choice=always"}, {"vcm"}, {"bpm", "merge=all"}}, {"initial_radius=0.02"}, 4,
                         64, 64, bound + kTruncationAt12);
}

// mmlt in the half-filled dim furnace above (max-bounces 12, truncation at
// most 4e-4): bdpt's medium vertices inside a Markov chain, the tracking
// draws fresh per proposal (pseudo-marginal, still exact). Errors from the 32
// chain groups, thresholds from Student's t with 31 degrees of freedom
// (Bonferroni over the blocks, family-wise 1e-3); 24 x 18 pixels, 512 passes, seed 7.
TEST(MediumIntegrators, MmltFurnaceStaysAtHalf) {
    const auto scene = tbtest::loadScene(dimFurnaceRoom() + kHalfBox, true);
    tbtest::RenderSpec rs;
    rs.integrator = "mmlt";
    rs.maxBounces = 12;
    rs.width = 24, rs.height = 18, rs.spp = 512;
    expectChainAtHalf(tbtest::renderBlocks(*scene, rs), kTruncationAt12, "mmlt");
}

// vcm and bpm against bdpt on the three clouds (48 x 36 pixels in 6 x 6
// blocks; bdpt 128 passes, seed 1000; vcm and bpm 64 passes, seed 7) with
// merges everywhere (merge=all, vcm merge_choice=always), at their default
// radius: their bias is the kernels' past the cloud's edges and the walls,
// stated as in VpmAgreesWithPtOnCloud (5% of the block + 0.003); every block
// within the Bonferroni z (family-wise 1e-3) of the two standard errors plus
// that, the image mean within 4 sigma + 3%. (Their error falling with passes:
// photon_test's Convergence.VcmAndBpmInTheCloudErrorSlope.) Not bpm on
// cloud_small: the two pixels that see its 0.1 m luminaire get their value
// from the camera ray alone (bpm has no t = 1 splat to weigh it against), a
// coverage of the pixel and a delta-tracked transmittance through the
// medium that are 0 or 1 per sample, so at 64 passes they are as noisy as
// pt's (seed 7: 112.6 and 84.5 against bdpt's 103.2 and 103.1, pt the same
// to 4 digits) while the block's spread, estimated from passes that rarely
// see the tail, is not (worst block z 465, with nee=true as with nee=false);
// the slope test covers bpm there.
TEST(MediumIntegrators, VcmAndBpmAgreeWithBdptOnClouds) {
    for (const char* name : {"cloud.geom", "cloud_small.geom", "cloud64.geom"}) {
        const auto scene = tbtest::loadScene(name);
        tbtest::RenderSpec rs;
        rs.integrator = "bdpt", rs.spp = 128, rs.seed = 1000;
        const auto ref = tbtest::renderBlocks(*scene, rs);
        for (const std::vector<std::string>& c : {std::vector<std::string>{"vcm", "merge=all", "merge_choice=always"},
                                                  {"bpm", "merge=all"}}) {
            if (c[0] == "bpm" && std::string(name) == "cloud_small.geom") continue;
            rs.integrator = c[0], rs.spp = 64, rs.seed = 7;
            rs.params.assign(c.begin() + 1, c.end());
            const auto b = tbtest::renderBlocks(*scene, rs);
            expectBlocksAgree(b, ref, 0.05, 0.003, 0.03, std::string(name) + " " + c[0] + " against bdpt");
            EXPECT_EQ(b.stats.counters.invalidSamples, 0u);
        }
    }
}

// vpm (its defaults, and the beam estimate with the shrinking radius)
// against pt on cloud.geom, 48 x 36 pixels in 6 x 6 blocks (seed 7): pt
// with 512 passes is the reference. Tolerance per block: the Bonferroni z
// (family-wise 1e-3) of the two standard errors combined, plus the density
// estimation bias, stated as 5% of pt's block mean + 0.003 (the cloud's
// edges, where the kernel reaches past the medium, and the room's corners);
// image mean within 4 sigma + 3%.
TEST(MediumIntegrators, VpmAgreesWithPtOnCloud) {
    const auto scene = tbtest::loadScene("cloud.geom");
    tbtest::RenderSpec rs;
    rs.spp = 512;
    const auto ref = tbtest::renderBlocks(*scene, rs);
    for (const std::vector<std::string>& variant :
         {std::vector<std::string>{}, std::vector<std::string>{"radius=shrinking", "estimator=beam"}}) {
        rs.integrator = "vpm";
        rs.params = {"photons=20000", "volume_photons=20000"};
        rs.params.insert(rs.params.end(), variant.begin(), variant.end());
        rs.spp = 32;
        const auto b = tbtest::renderBlocks(*scene, rs);
        const std::string what = variant.empty() ? "defaults" : "radius=shrinking estimator=beam";
        expectBlocksAgree(b, ref, 0.05, 0.003, 0.03, "cloud.geom vpm " + what + " against pt");
    }
}
