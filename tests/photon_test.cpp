// Photon maps and photon tracing: the k-d trees against brute force, flux
// conservation, --max-bounces, determinism; the density estimate's claimed
// unbiasedness on uniform densities; pm's and ppm's convergence to bdpt.
// Each statistical test states its seed and tolerance.
#include <gtest/gtest.h>

#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <numeric>

#include "core/lights/image_emission.h"
#include "core/scene/camera.h"
#include "integrators/photon/density.h"
#include "core/photon_map/photon_map.h"
#include "integrators/photon/photon_tracer.h"
#include "tests/test_util.h"

namespace {

using tb::Photon;
using tb::PhotonIndexKind;
using tb::PhotonNeighbor;
using tb::Vec3;

std::vector<Photon> pointsToPhotons(const std::vector<Vec3>& pts) {
    std::vector<Photon> ph(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) ph[i].p = pts[i], ph[i].n = {0, 1, 0}, ph[i].power = 1;
    return ph;
}

// Point sets: random in a box, heavy duplicates, all on one plane, one point repeated, and a large one.
std::vector<std::pair<std::string, std::vector<Vec3>>> pointSets() {
    std::vector<std::pair<std::string, std::vector<Vec3>>> sets;
    tb::Rng rng(21, 0, 0);
    std::vector<Vec3> random, dup, plane, same(300, Vec3{0.5f, 0.5f, 0.5f});
    for (int i = 0; i < 20000; ++i) random.push_back({rng.uniform() * 6 - 3, rng.uniform() * 3, rng.uniform() * 6 - 3});
    for (int i = 0; i < 4000; ++i) {
        const Vec3 p{rng.uniform(), rng.uniform(), rng.uniform()};
        for (int c = 0; c < 5; ++c) dup.push_back(p);
    }
    for (int i = 0; i < 20000; ++i) plane.push_back({rng.uniform() * 6 - 3, 0.0f, rng.uniform() * 6 - 3});
    sets.push_back({"random", random});
    sets.push_back({"duplicates", dup});
    sets.push_back({"coplanar", plane});
    sets.push_back({"one-point", same});
    // Large enough for FLANN's two trees (photon_map.cpp), with a slab of
    // duplicates on the split plane.
    std::vector<Vec3> large;
    for (int i = 0; i < 250000; ++i) large.push_back({rng.uniform() * 6 - 3, rng.uniform() * 3, rng.uniform() * 6 - 3});
    for (int i = 0; i < 2000; ++i) large.push_back({0.0f, rng.uniform() * 3, rng.uniform() * 6 - 3});
    sets.push_back({"large", large});
    return sets;
}

// The same photons within sqrt(r2) of x as brute force (in any order).
void expectRadiusEqualsBruteForce(const tb::PhotonMap& map, Vec3 x, float r2, const std::string& what) {
    std::vector<PhotonNeighbor> a, b;
    map.withinRadius(x, r2, a);
    tb::withinRadiusBruteForce(map.photons(), x, r2, b);
    auto byIndex = [](const PhotonNeighbor& u, const PhotonNeighbor& v) { return u.index < v.index; };
    std::sort(a.begin(), a.end(), byIndex);
    std::sort(b.begin(), b.end(), byIndex);
    ASSERT_EQ(a.size(), b.size()) << tb::photonIndexName(map.kind()) << " " << what << " r2 " << r2;
    for (size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i].index, b[i].index) << tb::photonIndexName(map.kind()) << " " << what;
}

// The trees are exact: the same distances as brute force, in the same order;
// every returned index has the distance reported. (With ties at the k-th
// distance, which index is returned may differ; the distances may not.)
TEST(PhotonMap, KnnAndRadiusEqualBruteForce) {
    for (PhotonIndexKind kind : {PhotonIndexKind::Flann, PhotonIndexKind::Nanoflann}) {
        for (const auto& [name, pts] : pointSets()) {
            tb::PhotonMap map(kind);
            map.build(pointsToPhotons(pts));
            const auto& ph = map.photons();
            tb::Rng rng(22, 0, 0);
            std::vector<PhotonNeighbor> a, b;
            for (int q = 0; q < 300; ++q) {
                // Queries at data points (exact hits, ties) and anywhere in the box.
                const Vec3 x = q % 3 == 0 ? pts[size_t(rng.uniform() * pts.size())]
                                          : Vec3{rng.uniform() * 6 - 3, rng.uniform() * 3, rng.uniform() * 6 - 3};
                for (int k : {1, 10, 50, 100}) {
                    for (float maxD2 : {INFINITY, 0.04f}) {
                        map.knn(x, k, maxD2, a);
                        tb::knnBruteForce(ph, x, k, maxD2, b);
                        ASSERT_EQ(a.size(), b.size()) << tb::photonIndexName(kind) << " " << name << " k " << k;
                        for (size_t i = 0; i < a.size(); ++i) {
                            ASSERT_EQ(a[i].dist2, b[i].dist2) << tb::photonIndexName(kind) << " " << name << " k " << k << " i " << i;
                            const Vec3 d = x - ph[a[i].index].p;
                            ASSERT_EQ(a[i].dist2, d.x * d.x + d.y * d.y + d.z * d.z);
                        }
                    }
                }
                for (float r2 : {0.0025f, 0.09f}) expectRadiusEqualsBruteForce(map, x, r2, name);
            }
        }
    }
}

// The hashed grid (radius queries only, up to the radius it was built for:
// 0.3 m here) returns the photons brute force does, at data points and
// anywhere in the box, on every point set; k-nearest queries are refused.
TEST(PhotonMap, GridRadiusEqualsBruteForce) {
    for (const auto& [name, pts] : pointSets()) {
        if (name == "large") continue;  // (FLANN's two trees; one grid is one grid)
        tb::PhotonMap map(PhotonIndexKind::Grid);
        map.build(pointsToPhotons(pts), 0.3f);
        tb::Rng rng(24, 0, 0);
        for (int q = 0; q < 1000; ++q) {
            const Vec3 x = q % 3 == 0 ? pts[size_t(rng.uniform() * pts.size())]
                                      : Vec3{rng.uniform() * 6 - 3, rng.uniform() * 3, rng.uniform() * 6 - 3};
            for (float r2 : {0.0001f, 0.0025f, 0.09f}) expectRadiusEqualsBruteForce(map, x, r2, name);
        }
        std::vector<PhotonNeighbor> nb;
        EXPECT_THROW(map.knn(pts[0], 5, INFINITY, nb), std::logic_error);
    }
    tb::PhotonMap map(PhotonIndexKind::Grid);
    EXPECT_THROW(map.build(pointsToPhotons({{0, 0, 0}}), 0.0f), std::invalid_argument) << "a grid needs its radius";
}

// The shrinking radius after n passes, against the closed form of Knaus and
// Zwicker's product: r_n^2 = r_1^2 prod_{i=1}^{n-1} (i + alpha) / (i + 1)
// = r_1^2 Gamma(n + alpha) / (Gamma(1 + alpha) Gamma(n + 1)); the volume
// radius r_n^3 by the same factor (vpm). n = 1, 7, 40 passes, alpha = 0.6667
// and 0.3, r_1 = 0.05 m; float against double: 1e-5 relative.
TEST(PhotonRadius, ShrinkingScheduleMatchesTheClosedForm) {
    const auto scene = tbtest::loadScene("scene3.geom");
    const auto cloud = tbtest::loadScene("cloud_small.geom");
    const tb::Camera camera(tb::CameraParams{}, 8, 6);
    for (const char* alpha : {"0.6667", "0.3"})
        for (int n : {1, 7, 40}) {
            const double a = std::stod(alpha);
            const double f = std::exp(std::lgamma(n + a) - std::lgamma(1 + a) - std::lgamma(n + 1.0));
            tb::RenderSettings settings;
            settings.spp = n;
            // The integrator's statistics after n passes.
            auto statsAfter = [&](const tb::Scene& sc, const char* name, std::vector<std::string> params) {
                params.insert(params.end(), {"initial_radius=0.05", std::string("alpha=") + alpha});
                auto integ = tb::makeIntegrator(name, tb::ParamMap::fromStrings(params));
                tb::RenderContext ctx{sc, camera, 5, {}, 5};
                tb::render(ctx, *integ, settings);
                tb::IntegratorStats st;
                integ->reportStats(st);
                return st;
            };
            const tb::IntegratorStats st = statsAfter(*scene, "ppm", {"photons_per_pass=200", "estimate=photons"});
            EXPECT_NEAR(st.numbers.at("final_radius_m"), 0.05 * std::sqrt(f), 1e-5 * 0.05) << "ppm alpha " << alpha << " n " << n;
            const tb::IntegratorStats vs = statsAfter(*cloud, "vpm", {"photons=200", "volume_photons=200", "radius=shrinking"});
            EXPECT_NEAR(vs.numbers.at("final_radius_m"), 0.05 * std::sqrt(f), 1e-5 * 0.05) << "vpm alpha " << alpha << " n " << n;
            EXPECT_NEAR(vs.numbers.at("final_volume_radius_m"), 0.05 * std::cbrt(f), 1e-5 * 0.05) << "vpm alpha " << alpha << " n " << n;
        }
}

// The beam query (integrators/photon/density.h) finds exactly the photons
// within r of the segment whose projection lies on it, each once, sorted by t,
// with every index (the grid built for the balls it asks for): brute force
// over the four point sets, 300 random segments each (seed Rng(25, 0, 0)),
// r = 0.02, 0.1 and 0.3 m, segments of up to 6 m and of length 0.
TEST(PhotonMap, BeamQueryEqualsBruteForce) {
    for (const auto& [name, pts] : pointSets())
        for (PhotonIndexKind kind : {PhotonIndexKind::Grid, PhotonIndexKind::Flann, PhotonIndexKind::Nanoflann}) {
            if (name == "large") continue;  // the trees' split is KnnAndRadiusEqualBruteForce's
            tb::PhotonMap map(kind);
            map.build(pointsToPhotons(pts), tb::kBeamQueryRadiusFactor * 0.3f);
            tb::Rng rng(25, 0, 0);
            std::vector<PhotonNeighbor> nb;
            std::vector<tb::BeamPhoton> got;
            for (int q = 0; q < 300; ++q) {
                const Vec3 o = q % 3 == 0 ? pts[size_t(rng.uniform() * pts.size())]
                                          : Vec3{rng.uniform() * 6 - 3, rng.uniform() * 3, rng.uniform() * 6 - 3};
                const Vec3 d = tb::normalize(Vec3{rng.uniform() - 0.5f, rng.uniform() - 0.5f, rng.uniform() - 0.5f});
                const float t0 = rng.uniform() - 0.5f, t1 = q % 10 == 0 ? t0 : t0 + rng.uniform() * 6;
                for (float r : {0.02f, 0.1f, 0.3f}) {
                    tb::beamPhotons(map, o, d, t0, t1, r, 1000, nb, got);
                    std::vector<uint32_t> want;
                    for (size_t i = 0; i < map.size(); ++i) {  // the map's order (build sorts them spatially)
                        const Vec3 v = map.photons()[i].p - o;
                        const float t = tb::dot(v, d);
                        const Vec3 perp = v - d * t;
                        if (t >= t0 && t < t1 && tb::dot(perp, perp) < r * r) want.push_back(uint32_t(i));
                    }
                    std::vector<uint32_t> have;
                    for (size_t i = 0; i < got.size(); ++i) {
                        have.push_back(got[i].index);
                        if (i > 0) {
                            ASSERT_LE(got[i - 1].t, got[i].t) << "not sorted by t";
                        }
                    }
                    std::sort(have.begin(), have.end());
                    ASSERT_EQ(have, want) << tb::photonIndexName(kind) << " " << name << " query " << q << " r " << r;
                }
            }
        }
}

// ppm sums the photons of its fixed-radius estimate in photon order, so every
// range search gives the same image bits (scene5: glass, caustics; every
// estimate and radius rule, the gathered map read at twice the radius);
// pm's k-nearest estimate refuses the grid.
TEST(PhotonMap, PpmImageIsTheSameForEveryRangeSearch) {
    const auto scene = tbtest::loadScene("scene5.geom");
    for (const char* estimate : {"estimate=gather", "estimate=nee", "estimate=photons"})
    for (const char* radius : {"radius=global", "radius=pixel"}) {
        if (std::string(estimate) == "estimate=gather" && std::string(radius) == "radius=pixel") continue;  // refused
        std::vector<float> first;
        for (const char* index : {"index=grid", "index=flann", "index=nanoflann"}) {
            tbtest::RenderSpec rs;
            rs.integrator = "ppm", rs.width = 32, rs.height = 24, rs.spp = 4;
            rs.params = {"photons_per_pass=5000", estimate, radius, index};
            const auto b = tbtest::renderBlocks(*scene, rs);
            if (first.empty()) first = b.image;
            else
                EXPECT_EQ(0, std::memcmp(first.data(), b.image.data(), first.size() * sizeof(float)))
                    << estimate << " " << radius << " " << index;
        }
    }
    EXPECT_THROW(tb::makeIntegrator("pm", tb::ParamMap::fromStrings({"index=grid"})), tb::ParamError);
}

// The density estimate is unbiased on a uniform density (the k-th neighbour
// sets the radius and is left out): photons of power 1 uniform on the unit
// square at lambda = 20000 / m^2; 2000 queries on grids spaced 0.08 m (more
// than two radii, r ~ 0.028 m, so the estimates are nearly independent) over
// 20 independent point sets (seeds Rng(23, set, i)). Relative standard error
// per estimate ~ 1 / sqrt(k - 1) = 0.14, so 0.32% for the mean; tolerance
// 4 sigma = 1.3%. Leaving the k-th photon in would add k / (k - 1) - 1 = 2%.
TEST(PhotonEstimate, UnbiasedOnUniformDensity) {
    for (auto kernel : {tb::PhotonKernel::Box, tb::PhotonKernel::Cone, tb::PhotonKernel::Epanechnikov}) {
        double sum = 0, sum2 = 0;
        int n = 0;
        for (int set = 0; set < 20; ++set) {
            std::vector<Photon> ph(20000);
            for (size_t i = 0; i < ph.size(); ++i) {
                tb::Rng rng(23, uint64_t(set), i);
                ph[i].p = {rng.uniform(), 0, rng.uniform()};
                ph[i].n = {0, 1, 0};
                ph[i].power = 1;
            }
            tb::PhotonMap map;
            map.build(ph);
            std::vector<PhotonNeighbor> scratch;
            for (int gx = 0; gx < 10; ++gx)
                for (int gz = 0; gz < 10; ++gz) {
                    const tb::PhotonQuery q{{0.14f + 0.08f * gx, 0, 0.14f + 0.08f * gz}, {0, 1, 0}, 0, false};
                    const double e = tb::photonDensityKnn(map, q, 50, 1.0f, kernel, scratch) / 20000.0;
                    sum += e, sum2 += e * e, ++n;
                }
        }
        const double mean = sum / n, se = std::sqrt((sum2 / n - mean * mean) / (n - 1));
        EXPECT_LT(se, 0.005) << "test too noisy";
        EXPECT_NEAR(mean, 1.0, 4 * se) << tb::photonKernelName(kernel) << " mean " << mean << " se " << se;
    }
}

tb::PhotonTraceResult trace(const tb::Scene& scene, int64_t n, int maxStored, int threads, bool causticOnly = false,
                            const tb::EmissionDistribution* emission = nullptr) {
    const tb::Camera camera(tb::CameraParams{}, 8, 6);
    tb::RenderContext ctx{scene, camera, 5, {}, 9};
    tb::PhotonTraceSettings s;
    s.count = n;
    s.maxStoredBounces = maxStored;
    s.specular = scene.features().specular();
    s.emission = emission;
    if (causticOnly) s.surface = tb::SurfaceStore::Caustic;
    tbb::task_arena arena(threads);
    tb::PhotonTraceResult r;
    arena.execute([&] { r = tb::tracePhotons(ctx, s); });
    return r;
}

// Photons stored at their first hits carry the luminaires' total power
// sum pi A Le, to float precision (each photon carries P / n rounded to float,
// relative error <= 6e-8; summed in double), in closed diffuse rooms where
// every photon lands: scene3 (one light), scene8 (four lights, chosen by power).
TEST(PhotonTracer, FirstHitsCarryTheTotalPower) {
    for (const char* name : {"scene3.geom", "scene8.geom"}) {
        const auto scene = tbtest::loadScene(name);
        const int64_t n = 100000;
        const auto r = trace(*scene, n, 0, 2);
        ASSERT_EQ(int64_t(r.photons.size()), n) << name << ": every photon lands on a diffuse surface";
        double sum = 0;
        for (const Photon& p : r.photons) {
            sum += p.power;
            ASSERT_EQ(p.bounces, 0);
        }
        double P = 0;
        for (int i = 0; i < scene->primitiveCount(); ++i) {
            const auto& prim = scene->primitive(i);
            if (prim.material.isEmissive()) P += tb::kPi * double(prim.area) * prim.material.Le;
        }
        EXPECT_NEAR(sum, P, 1e-6 * P) << name;
        EXPECT_NEAR(scene->totalLightPower(), P, 1e-6 * P) << name;
    }
}

// Photons emitted by image (light_paths=image) carry Le pi / pdfA with the
// distribution's pdfA, so each region receives the flux it receives by
// power, in expectation: scene9's first hits (closed rooms, every photon
// lands) binned on a 10 x 10 grid over x and z (one cell per room, walls on
// cell edges), the cell's flux summed over 300000 photons each way (seed 9,
// the image estimate from 4096 camera paths of the default view, floor 0.1),
// per cell within the Bonferroni z (alpha 1e-3 over the 100 cells) of
// se = sqrt(var_power + var_image), a cell's variance the sum of its photons'
// squared flux (Poisson counts) less its square over n. A photon weighed by
// the power pdf instead would put about 90 times the camera room's share there.
TEST(PhotonTracer, ImageEmissionDepositsTheFluxPowerEmissionDoes) {
    const auto scene = tbtest::loadScene("scene9.geom");
    const auto image = tbtest::imageEmission(*scene);
    ASSERT_EQ(image->kind(), tb::EmissionKind::Image);
    ASSERT_LE(image->lightsHolding(0.8), 10);
    const int64_t n = 300000;
    const int G = 10;
    const Vec3 lo = scene->boundsMin(), ext = scene->boundsMax() - scene->boundsMin();
    auto bin = [&](const tb::PhotonTraceResult& r, std::vector<double>& s1, std::vector<double>& s2) {
        ASSERT_EQ(int64_t(r.photons.size()), n) << "every photon lands on a diffuse surface";
        s1.assign(G * G, 0.0), s2.assign(G * G, 0.0);
        for (const Photon& p : r.photons) {
            const int i = std::clamp(int((p.p.x - lo.x) / ext.x * G), 0, G - 1), k = std::clamp(int((p.p.z - lo.z) / ext.z * G), 0, G - 1);
            s1[size_t(i * G + k)] += p.power, s2[size_t(i * G + k)] += double(p.power) * p.power;
        }
        for (int c = 0; c < G * G; ++c) s2[size_t(c)] -= s1[size_t(c)] * s1[size_t(c)] / double(n);
    };
    std::vector<double> a1, a2, b1, b2;
    bin(trace(*scene, n, 0, 2), a1, a2);
    bin(trace(*scene, n, 0, 2, false, image.get()), b1, b2);
    const double z = tbtest::bonferroniZ(1e-3, G * G);
    for (int c = 0; c < G * G; ++c) {
        const double se = std::sqrt(std::max(0.0, a2[size_t(c)]) + std::max(0.0, b2[size_t(c)]));
        EXPECT_LE(std::fabs(b1[size_t(c)] - a1[size_t(c)]), z * se)
            << "cell " << c << ": by image " << b1[size_t(c)] << ", by power " << a1[size_t(c)] << " se " << se;
    }
}

// A photon stored after k events has k <= maxStoredBounces, and the limit is
// reached (so the tracer does not stop early); caustic photons are L S+ D only.
TEST(PhotonTracer, RespectsMaxBouncesAndPathTypes) {
    const auto scene = tbtest::loadScene("scene5.geom");
    for (int m : {0, 1, 4}) {
        const auto r = trace(*scene, 20000, m, 2);
        int atMax = 0;
        for (const Photon& p : r.photons) {
            ASSERT_LE(int(p.bounces), m);
            atMax += p.bounces == m;
            ASSERT_EQ(p.bounces == 0, (p.flags & Photon::kSpecularPath) && p.bounces == 0);
        }
        EXPECT_GT(atMax, 100) << "max " << m;
    }
    const auto c = trace(*scene, 20000, 4, 2, true);
    ASSERT_GT(c.photons.size(), 50u) << "the glass sphere focuses some photons";
    for (const Photon& p : c.photons) {
        EXPECT_GE(p.bounces, 1);
        EXPECT_TRUE(p.flags & Photon::kSpecularPath);
    }
}

// Same seed, same photons, bit for bit, with 1, 2 and 3 threads.
TEST(PhotonTracer, BitIdenticalForAnyThreadCount) {
    const auto scene = tbtest::loadScene("scene5.geom");
    const auto a = trace(*scene, 30000, 4, 1), b = trace(*scene, 30000, 4, 2), c = trace(*scene, 30000, 4, 3);
    ASSERT_EQ(a.photons.size(), b.photons.size());
    ASSERT_EQ(a.photons.size(), c.photons.size());
    EXPECT_EQ(0, std::memcmp(a.photons.data(), b.photons.data(), a.photons.size() * sizeof(Photon)));
    EXPECT_EQ(0, std::memcmp(a.photons.data(), c.photons.data(), a.photons.size() * sizeof(Photon)));
}

// memoryEstimate, announced before allocation, bounds the bytes the maps
// actually held (reported as map_bytes), at the defaults, on scene4 and scene5
// (caustic map), for pm and ppm; and is not a gross overestimate (< 4x).
TEST(PhotonMemory, EstimateBoundsTheMaps) {
    for (const char* name : {"scene4.geom", "scene5.geom"}) {
        const auto scene = tbtest::loadScene(name);
        const tb::Camera camera(tb::CameraParams{}, 16, 12);
        const tb::RenderContext ctx{*scene, camera, 5, {}, 1};
        for (const char* integ : {"pm", "ppm"}) {
            auto it = tb::makeIntegrator(integ, {});
            const double estimate = double(it->memoryEstimate(ctx));
            tb::RenderSettings settings;
            settings.spp = 2;
            tb::render(ctx, *it, settings);
            tb::IntegratorStats st;
            it->reportStats(st);
            const double used = st.numbers.at("map_bytes");
            EXPECT_GT(used, 0) << name << " " << integ;
            EXPECT_GE(estimate, used) << name << " " << integ;
            EXPECT_LT(estimate, 4 * used) << name << " " << integ;
        }
    }
}

// --- convergence against bdpt -------------------------------------------------

constexpr int kW = 32, kH = 24;

// Pixels whose centre and corners see no luminaire (their variance is pt's, not the map's).
std::vector<char> indirectPixels(const tb::Scene& scene) {
    const tb::Camera camera(tb::CameraParams{}, kW, kH);
    std::vector<char> mask(kW * kH, 1);
    const float off[5][2] = {{0.5f, 0.5f}, {0.01f, 0.01f}, {0.99f, 0.01f}, {0.01f, 0.99f}, {0.99f, 0.99f}};
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x)
            for (const auto& o : off) {
                const auto h = scene.intersect(camera.generateRay(float(x) + o[0], float(y) + o[1]));
                if (h && scene.material(h->prim).isEmissive()) mask[y * kW + x] = 0;
            }
    return mask;
}

// RMSE of 4 x 4-pixel block means over the indirect pixels: averaging blocks
// takes out most of the per-pixel sampling noise, so what remains is mostly the
// density-estimation error (bias and the maps' low-frequency noise).
double rmse(const std::vector<float>& a, const std::vector<float>& b, const std::vector<char>& mask) {
    constexpr int B = 4, bx = kW / B, by = kH / B;
    std::vector<double> sa(bx * by, 0), sb(bx * by, 0);
    std::vector<int> n(bx * by, 0);
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
            const int i = y * kW + x, k = (y / B) * bx + x / B;
            if (!mask[i]) continue;
            sa[k] += a[i], sb[k] += b[i], ++n[k];
        }
    double s = 0;
    int m = 0;
    for (int k = 0; k < bx * by; ++k)
        if (n[k] > 0) s += std::pow((sa[k] - sb[k]) / n[k], 2), ++m;
    return std::sqrt(s / m);
}

std::vector<float> renderImage(const tb::Scene& scene, const std::string& integrator, int spp,
                               const std::vector<std::string>& params, uint64_t seed) {
    tbtest::RenderSpec rs;
    rs.integrator = integrator;
    rs.width = kW, rs.height = kH, rs.spp = spp, rs.seed = seed, rs.params = params;
    return tbtest::renderBlocks(scene, rs).image;
}

// The long bdpt reference of a scene (1024 spp, seed 1000), rendered once per process.
const std::vector<float>& bdptReference(const std::string& name, const tb::Scene& scene) {
    static std::map<std::string, std::vector<float>> cache;
    auto& r = cache[name];
    if (r.empty()) r = renderImage(scene, "bdpt", 1024, {}, 1000);
    return r;
}

// pm's error against a long bdpt reference (1024 spp, seed 1000) falls as the
// photon count grows: 1000, 8000, 64000 photons per map, 16 passes each (seed 5).
// With k = 50 the radius shrinks as photons^-1/2, so the blur (bias) falls;
// the requirement is a strictly falling RMSE over the indirect pixels.
TEST(Convergence, PmErrorFallsWithPhotonCount) {
    for (const char* name : {"scene3.geom", "scene4.geom"}) {
        const auto scene = tbtest::loadScene(name);
        const auto mask = indirectPixels(*scene);
        const auto& ref = bdptReference(name, *scene);
        std::vector<double> err;
        for (int photons : {1000, 8000, 64000}) {
            const auto img = renderImage(*scene, "pm", 16, {"photons=" + std::to_string(photons)}, 5);
            err.push_back(rmse(img, ref, mask));
        }
        std::printf("%s pm RMSE at 1000, 8000, 64000 photons: %.5f %.5f %.5f\n", name, err[0], err[1], err[2]);
        EXPECT_LT(err[1], err[0]) << name;
        EXPECT_LT(err[2], err[1]) << name;
    }
}

// The least-squares slope of log RMSE (block means, `mask`) on log passes at
// 16, 32, ..., 256 passes of `integrator` (independent sampler: i.i.d. camera
// passes, as the slope's theory assumes) against `ref`; the MSE at each pass
// count is the mean over runs with `seeds` (default: one run, seed 5).
double fittedSlope(const tb::Scene& scene, const char* integrator, const std::vector<std::string>& params,
                   const std::vector<float>& ref, const std::vector<char>& mask, const std::string& what,
                   const std::vector<uint64_t>& seeds = {5}, int64_t first = 16) {
    const tb::Camera camera(tb::CameraParams{}, kW, kH);
    std::vector<double> logN, mse(5, 0.0), logE;
    for (uint64_t seed : seeds) {
        tb::RenderContext ctx{scene, camera, 5, {}, seed};
        auto integ = tb::makeIntegrator(integrator, tb::ParamMap::fromStrings(params));
        tb::RenderSettings settings;
        settings.spp = int(first * 16);
        settings.sampler = tb::SamplerKind::Independent;
        size_t k = 0;
        tb::render(ctx, *integ, settings, [&](const tb::Film& film, int64_t spp, double) {
            if (spp < first || (spp & (spp - 1)) || k >= mse.size()) return;
            if (seed == seeds[0]) logN.push_back(std::log(double(spp)));
            mse[k++] += std::pow(rmse(film.image(0, spp), ref, mask), 2) / double(seeds.size());
        });
    }
    if (logN.size() != 5) return NAN;
    for (double m : mse) logE.push_back(0.5 * std::log(m));
    const double mx = std::accumulate(logN.begin(), logN.end(), 0.0) / logN.size();
    const double my = std::accumulate(logE.begin(), logE.end(), 0.0) / logE.size();
    double sxy = 0, sxx = 0;
    for (size_t i = 0; i < logN.size(); ++i) sxy += (logN[i] - mx) * (logE[i] - my), sxx += (logN[i] - mx) * (logN[i] - mx);
    const double slope = sxy / sxx;
    std::printf("%s RMSE at %lld..%lld passes:", what.c_str(), (long long)first, (long long)first * 16);
    for (double e : logE) std::printf(" %.5f", std::exp(e));
    std::printf("; slope %.3f\n", slope);
    return slope;
}

// ppm's error falls with passes at the rate theory gives for alpha = 2/3
// (Knaus and Zwicker 2011): variance ~ N^-alpha and bias ~ N^(alpha - 1), so
// RMSE ~ N^-1/3 for the density estimate, and N^-1/2 for the camera-sample
// noise that the block means leave. One run of 256 passes (seed 5,
// photons_per_pass=10000, estimate=photons: the density estimate
// alone), snapshots at 16, 32, ..., 256 passes (the asymptotic regime: the first few passes fall faster, the analysis is for large N),
// against bdpt at 1024 spp (seed 1000; its block noise is below a tenth of the
// errors measured); the least-squares slope of log RMSE on log N must lie in
// [-0.6, -0.2]: the theory's -1/3 .. -1/2 with 0.1 either side for the noise of a
// five-point fit. scene3 and scene4. (The default, estimate=gather, has 3x
// smaller errors, near this reference's own block noise: its slope is not
// measurable against it; PpmWithGatheringAgreesWithPt covers its limit.)
TEST(Convergence, PpmErrorSlopeMatchesTheory) {
    for (const char* name : {"scene3.geom", "scene4.geom"}) {
        const auto scene = tbtest::loadScene(name);
        for (const char* estimate : {"estimate=photons"}) {
            const double slope = fittedSlope(*scene, "ppm", {"photons_per_pass=10000", estimate}, bdptReference(name, *scene),
                                             indirectPixels(*scene), std::string(name) + " ppm " + estimate);
            EXPECT_LT(slope, -0.2) << name << " " << estimate;
            EXPECT_GT(slope, -0.6) << name << " " << estimate;
        }
    }
}

// vpm's consistent variants the same way: Knaus and Zwicker's analysis holds
// for the volume estimate with r^3 in place of r^2 (variance ~ N^-alpha, bias
// ~ N^(alpha - 1)) and for the beam, whose kernel is 2-D across the ray, with
// r^2; so the same interval [-0.6, -0.2] for alpha = 2/3. cloud_small.geom
// (the medium lit from outside), photons=10000 volume_photons=10000,
// initial_radius=0.1, against pt at 4096 spp (seed 1000), the pixels that
// see no luminaire.
TEST(Convergence, VpmErrorSlopeMatchesTheory) {
    const auto scene = tbtest::loadScene("cloud_small.geom");
    const std::vector<float> ref = renderImage(*scene, "pt", 4096, {}, 1000);
    const std::vector<char> mask = indirectPixels(*scene);
    for (const char* estimator : {"estimator=collision", "estimator=beam"}) {
        const double slope = fittedSlope(*scene, "vpm",
                                         {"photons=10000", "volume_photons=10000", "radius=shrinking", "initial_radius=0.1", estimator},
                                         ref, mask, std::string("cloud_small vpm ") + estimator);
        EXPECT_LT(slope, -0.2) << estimator;
        EXPECT_GT(slope, -0.6) << estimator;
    }
}

// vcm's and bpm's error on what is seen through scene5's glass sphere: the
// floor and the caustic under the sphere, S D S paths for the eye, which only
// merges sample well. With r_i^2 = r_1^2 i^(alpha - 1) (alpha = 0.75), a merge's
// variance per pass grows as 1 / r_i^2 and its bias falls as r_i^2, so on its
// own its RMSE falls as N^-alpha/2 = N^-0.375 (variance) or N^(alpha-1) =
// N^-0.25 (bias), whichever dominates (Georgiev et al. 2012, sec. 5; Knaus and
// Zwicker 2011). Combined with connections (vcm) or with the camera reaching
// the luminaire and next-event estimation (bpm) under MIS, a pass's variance V_i is not stationary: eta
// shrinks with r_i^2, weight moves from merges to the other strategies, and V_i
// may fall as i^-g (0 <= g <= 1), which makes the average's RMSE fall as fast as
// N^-(1+g)/2 before the merges' N^-0.375 takes over. So the fitted slope lies
// between -1 and -0.25; with 0.1 either side for the noise of a five-point fit,
// in [-1.1, -0.15]: the upper bound is what says the error keeps falling
// (consistency). Measured: vcm -0.66, bpm -0.66 (16..256 passes; -0.54
// with nee=false), vcm -0.61, bpm -0.51 with nee=false (64..1024). The MSE at 16, 32, ..., 256 passes is averaged over
// seeds 5, 6 and 7 (one run's is dominated by a few S D S outliers); vcm with
// vmis=false (its scales are learnt in the first passes). Reference: pt at
// 16384 spp (seed 1000), unbiased for these paths (its BSDF samples reach the
// luminaire through the glass). The pixels: those whose first hit, at the
// centre or a corner, is glass.
TEST(Convergence, VcmThroughSphereErrorSlopeMatchesTheory) {
    const auto scene = tbtest::loadScene("scene5.geom");
    const std::vector<float> ref = renderImage(*scene, "pt", 16384, {}, 1000);
    std::vector<char> mask = tbtest::nonDeltaFirstHitMask(*scene, kW, kH);
    int n = 0;
    for (char& m : mask) m = !m, n += m;
    ASSERT_GT(n, 20) << "too few pixels see the sphere";
    for (const char* integrator : {"vcm", "bpm"}) {
        // vcm with vmis=false: the variance-aware scales are learnt over the first 8 passes, so its passes are not
        // i.i.d.; and merge_choice=always, so that every pass merges (under moments none would here).
        const std::vector<std::string> params = std::string(integrator) == "vcm" ? std::vector<std::string>{"vmis=false", "merge_choice=always"}
                                                                                 : std::vector<std::string>{};
        const double slope =
            fittedSlope(*scene, integrator, params, ref, mask, std::string("scene5 through the sphere ") + integrator, {5, 6, 7});
        EXPECT_LT(slope, -0.15) << integrator;
        EXPECT_GT(slope, -1.1) << integrator;
    }
}

// vcm and bpm in the cloud: point-point merges in 3-D at medium vertices,
// r_v,i^3 = r_1^3 i^(alpha - 1), so a volume merge's variance per pass grows
// as 1 / r_v^3 and its bias falls as r_v^2 ~ i^(2 (alpha - 1) / 3): on its own
// its RMSE falls as N^-alpha/2 = N^-0.375 (variance) or N^-1/6 (bias), and
// under MIS with the connections (vcm) or the camera reaching the luminaire
// and next-event estimation (bpm) as fast as N^-1 (the argument above); so the slope lies in
// [-1.1, -0.1] with the five-point fit's noise, the upper bound saying the
// error keeps falling (consistency). cloud_small, merges everywhere
// (merge=all; vcm with merge_choice=always and vmis=false, so its passes are
// i.i.d.), against bdpt at 1024 spp (seed 1000), the pixels that see no
// luminaire, seed 5.
TEST(Convergence, VcmAndBpmInTheCloudErrorSlope) {
    const auto scene = tbtest::loadScene("cloud_small.geom");
    const std::vector<float> ref = renderImage(*scene, "bdpt", 1024, {}, 1000);
    const std::vector<char> mask = indirectPixels(*scene);
    for (const char* integrator : {"vcm", "bpm"}) {
        std::vector<std::string> params = {"merge=all"};
        if (std::string(integrator) == "vcm") params.insert(params.end(), {"merge_choice=always", "vmis=false"});
        const double slope = fittedSlope(*scene, integrator, params, ref, mask, std::string("cloud_small ") + integrator, {5});
        EXPECT_LT(slope, -0.1) << integrator;
        EXPECT_GT(slope, -1.1) << integrator;
    }
}

// Every block of `b` within the Bonferroni z (alpha 1e-3) of `ref` plus the
// edge-darkening bound (below) as a fraction of the block's value, and at
// least half the blocks known to 5% (so that the test has power).
// ppm (256 passes, seed 3, photons_per_pass=10000, plus `params`) against
// `reference` (1024 spp, seed 1000), 8 x 8 blocks of 32 x 24, with the
// tolerance the comment below derives.
void expectPpmAgrees(const char* name, const char* reference, const std::vector<std::string>& params) {
    const auto scene = tbtest::loadScene(name);
    tbtest::RenderSpec rs;
    rs.width = kW, rs.height = kH, rs.block = 8;
    rs.integrator = reference, rs.spp = 1024, rs.seed = 1000;
    const auto ref = tbtest::renderBlocks(*scene, rs);
    rs.integrator = "ppm", rs.spp = 256, rs.seed = 3, rs.params = {"photons_per_pass=10000"};
    std::string what = std::string(name) + " ppm";
    for (const std::string& kv : params) rs.params.push_back(kv), what += " " + kv;
    what += std::string(" vs ") + reference;
    const auto b = tbtest::renderBlocks(*scene, rs);
    const double z = tbtest::bonferroniZ(1e-3, int(b.mean.size()) + 1);
    // The largest radius: r1 = 0.06 m, twice that for the gathered global map.
    bool gather = true;
    for (const std::string& kv : params) gather = gather && kv.rfind("estimate=", 0) != 0;
    const double edge = 2 / (3 * 3.14159265358979) * (120.0 / 144.0) * (gather ? 0.12 : 0.06);
    int blocks = 0;
    for (size_t k = 0; k < b.mean.size(); ++k) {
        const double se = std::hypot(ref.stderr_[k], b.stderr_[k]);
        if (ref.mean[k] > 0 && se / ref.mean[k] < 0.05) ++blocks;
        EXPECT_LE(std::fabs(b.mean[k] - ref.mean[k]), z * se + edge * ref.mean[k])
            << what << " block " << k << ": " << b.mean[k] << " vs " << ref.mean[k] << " se " << se;
    }
    EXPECT_GE(blocks, int(b.mean.size()) / 2) << what << ": too few blocks known to 5%";
    EXPECT_LE(std::fabs(b.imageMean - ref.imageMean), z * std::hypot(ref.imageStderr, b.imageStderr) + edge * ref.imageMean)
        << what << " image mean " << b.imageMean << " vs " << ref.imageMean;
}

// A long ppm run agrees with bdpt on scene2 (mirror floor: caustics and the
// mirrored room) and scene5 (glass sphere): 8 x 8-pixel blocks of a 32 x 24
// image, ppm 256 passes (seed 3, photons_per_pass=10000) against bdpt 1024 spp
// (seed 1000). Tolerance per block: Bonferroni z (alpha 1e-3) times the
// combined standard error (from per-pass values; ppm's passes are independent
// though their radius shrinks, so this is the spread of the mix) plus the
// edge-darkening bound of integrator_test's furnaces, 2 / (3 pi) of the block
// value for a block entirely in the band near edges, scaled by the band's share
// 0.833 r1 = 5% at r1 = 0.06 m, the largest radius used... applied per block
// (the blocks here are large: 64 pixels spread over several surfaces).
TEST(Agreement, LongPpmAgreesWithBdpt) {
    for (const char* name : {"scene2.geom", "scene5.geom"}) expectPpmAgrees(name, "bdpt", {});
}

// Photons by image on scene10 (100 rooms, one seen; light_paths=image, with
// final gathering and with estimate=nee) against pt, as above: the
// estimate only shapes the luminaire choice, the floor keeps every luminaire
// (the ones whose light comes in through a doorway included) and the weight
// divides by its pdf, so no allowance is made beyond the radius bias.
TEST(Agreement, PpmWithImageEmissionAgreesWithPtOnScene10) {
    expectPpmAgrees("scene10.geom", "pt", {"light_paths=image"});
    expectPpmAgrees("scene10.geom", "pt", {"light_paths=image", "estimate=nee"});
}

// ppm with next-event estimation (nee=true) against pt: scene3 (diffuse),
// scene4 (the 0.1 m fixture, where direct light is nearly all of it) and scene5
// (glass sphere: its caustic reaches the floor only through photons). 8 x 8
// blocks of 32 x 24, pt 1024 spp (seed 1000), ppm 256 passes (seed 3,
// photons_per_pass=10000); tolerance as above, the edge bound scaled by the
// block's value (the photon term is only part of it, so this is loose where
// direct light dominates). Mutations it catches (checked by hand): photons
// at their first hit read as well (direct light counted twice: scene3's image
// 28% and scene5's 23% too bright), and caustic photons left out with the
// direct ones (3 blocks under scene5's sphere too dark).
TEST(Agreement, PpmWithNeeAgreesWithPt) {
    for (const char* name : {"scene3.geom", "scene4.geom", "scene5.geom"}) expectPpmAgrees(name, "pt", {"estimate=nee"});
}

// The default, final gathering (estimate=gather), the same way: direct light
// by light sampling, the global map read where the cosine sample lands, the
// caustic map at the visible point (scene5's caustic; scene2's mirror floor).
TEST(Agreement, PpmWithGatheringAgreesWithPt) {
    for (const char* name : {"scene3.geom", "scene4.geom", "scene5.geom"}) expectPpmAgrees(name, "pt", {});
}

// The split, tested alone: with estimate=nee the photons must carry exactly
// the light that light sampling does not, pt's indirect light. At N = 1
// event ppm reads no photon (every stored photon has one event and is
// marked direct), so ppm(N = 5) - ppm(N = 1) is the photon term, and
// pt(N = 5) - pt(N = 1) the indirect light. Per 8 x 8 block of 32 x 24
// (scene3, scene4; pt 1024 spp seed 1000, ppm 256 passes seed 3,
// photons_per_pass=10000): within the Bonferroni z (alpha 1e-3) of the four
// standard errors combined (the two renders of one method share a seed, so
// treating them as independent overstates the noise of the difference),
// plus the edge-darkening bound of expectPpmAgrees, now as a fraction of the
// block's indirect light alone, so the bound is tighter where direct light
// dominates (scene4). What the difference cannot see: a photon that light
// sampling also counts (its first hit read at both N) cancels in it; the
// whole-image agreement (PpmWithNeeAgreesWithPt) catches that one (checked
// by hand: 28% too bright on scene3).
TEST(Agreement, PpmPhotonTermIsPtsIndirectLight) {
    for (const char* name : {"scene3.geom", "scene4.geom"}) {
        const auto scene = tbtest::loadScene(name);
        auto render = [&](const char* integrator, int N) {
            tbtest::RenderSpec rs;
            rs.width = kW, rs.height = kH, rs.block = 8, rs.maxBounces = N;
            rs.integrator = integrator;
            if (std::string(integrator) == "ppm") rs.spp = 256, rs.seed = 3, rs.params = {"photons_per_pass=10000", "estimate=nee"};
            else rs.spp = 1024, rs.seed = 1000;
            return tbtest::renderBlocks(*scene, rs);
        };
        const auto pt5 = render("pt", 5), pt1 = render("pt", 1), ppm5 = render("ppm", 5), ppm1 = render("ppm", 1);
        const double z = tbtest::bonferroniZ(1e-3, int(pt5.mean.size()));
        const double edge = 2 / (3 * 3.14159265358979) * (120.0 / 144.0) * 0.06;
        int known = 0;
        double indirectSum = 0, photonSum = 0;
        for (size_t k = 0; k < pt5.mean.size(); ++k) {
            const double indirect = pt5.mean[k] - pt1.mean[k], photons = ppm5.mean[k] - ppm1.mean[k];
            const double se = std::sqrt(std::pow(pt5.stderr_[k], 2) + std::pow(pt1.stderr_[k], 2) + std::pow(ppm5.stderr_[k], 2) +
                                        std::pow(ppm1.stderr_[k], 2));
            if (indirect > 0 && se / indirect < 0.1) ++known;
            indirectSum += indirect, photonSum += photons;
            EXPECT_LE(std::fabs(photons - indirect), z * se + edge * std::max(indirect, 0.0))
                << name << " block " << k << ": photon term " << photons << ", pt's indirect light " << indirect << " se " << se;
        }
        std::printf("%s: photon term %.5f, pt's indirect light %.5f (block means summed)\n", name, photonSum, indirectSum);
        EXPECT_GE(known, int(pt5.mean.size()) / 2) << name << ": too few blocks whose indirect light is known to 10%";
    }
}

// The same with each pixel's radius by Hachisuka and Jensen's statistics
// (radius=pixel): no pixel's radius exceeds r1, so the same bound holds.
TEST(Agreement, PpmWithPixelRadiiAgreesWithPt) {
    for (const char* name : {"scene3.geom", "scene5.geom"}) expectPpmAgrees(name, "pt", {"estimate=nee", "radius=pixel"});
}

}  // namespace
