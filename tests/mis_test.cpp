// Bidirectional bookkeeping: the densities BDPT assembles incrementally for a
// connection (stored subpath values + four recomputed entries) must equal the
// densities recomputed from scratch along the same vertex chain, and the MIS
// weights of all valid strategies of one path must sum to 1.
//
// Both evaluate the same pdf functions on the same vertices, so they agree to
// float rounding (1e-5 relative); what is tested is the bookkeeping: which
// vertex is whose predecessor, and the reversal at the connection. Weights are
// compared with explicit products p_s = prod_{i<s} pL[i] prod_{i>=s} pC[i]
// (in double) to 1e-4. Only connections BDPT would actually weigh (non-zero
// unweighted contribution) are checked. Seeds: RNG streams 0..N-1 of seed 99.
#include <gtest/gtest.h>

#include <limits>

#include "core/lights/emission.h"
#include "core/lights/light_sampler.h"
#include "integrators/bidirectional/emission_mis.h"
#include "core/lights/image_emission.h"
#include "integrators/bidirectional/merge_choice.h"
#include "integrators/bidirectional/subpath.h"
#include "integrators/bidirectional/variance_mis.h"
#include "integrators/bidirectional/vcm_mis.h"
#include "tests/test_util.h"

namespace {

struct Case {
    std::string scene;
    bool specular;
};

std::string glassMirrorRoom() {
    return "q -3 0 -3  -3 0 3  3 0 3  3 0 -3  s 0.8\n"
           "q -3 3 -3  3 3 -3  3 3 3  -3 3 3  d 0.7\n"
           "q -3 0 -3  3 0 -3  3 3 -3  -3 3 -3  d 0.7\n"
           "q -3 0 3  -3 3 3  3 3 3  3 0 3  d 0.7\n"
           "q -3 0 -3  -3 3 -3  -3 3 3  -3 0 3  d 0.5\n"
           "q 3 0 -3  3 0 3  3 3 3  3 3 -3  d 0.5\n"
           "q -0.5 2.8 -0.5  0.5 2.8 -0.5  0.5 2.8 0.5  -0.5 2.8 0.5  l 0.7 18\n"
           "s 0.6 0.8 0.2 0.6 t 1.5\n"
           "s -1.0 1.0 0.9 0.6 s 0.9\n";
}

// Paths k = 0 .. paths-1: a camera subpath through a random point of a 64 x 48
// image and a light subpath, from RNG stream k of the context's seed; for
// every connection (s, t) of at least minVertices vertices that bdpt would
// weigh (a strategy, non-zero unweighted contribution), fn(k, cam, light, s,
// t, rng); fn returns false to stop.
template <class Fn>
void forEachConnection(const tb::RenderContext& ctx, bool specular, int paths, int minVertices, Fn&& fn,
                       const tb::EmissionDistribution* emission = nullptr) {
    tb::Subpath cam, light;
    const int maxV = ctx.maxBounces + 2;
    for (int k = 0; k < paths; ++k) {
        tb::Sampler rng(tb::SamplerKind::Independent, ctx.seed, uint64_t(k), 0);
        const float x = rng.rng().uniform() * 64, y = rng.rng().uniform() * 48;
        tb::cameraSubpath(ctx, x, y, rng, maxV, specular, cam);
        tb::lightSubpath(ctx, rng, maxV - 1, specular, light, emission);
        for (int t = 1; t <= cam.size; ++t)
            for (int s = 0; s <= light.size; ++s) {
                const int n = s + t;
                if (n < std::max(2, minVertices) || n > maxV) continue;
                if (s == 0 && (cam.v[t - 1].inMedium() || !cam.v[t - 1].material->isEmissive())) continue;
                if (s > 0 && (light.v[s - 1].delta || (t > 1 && cam.v[t - 1].delta))) continue;  // not a strategy
                const float value = t == 1 ? tb::connectToCamera(ctx, light, s, &rng.rng()).value
                                           : tb::connectContribution(ctx, light, s, cam, t, &rng.rng());
                if (!(value > 0)) continue;
                if (!fn(k, cam, light, s, t, rng)) return;
            }
    }
}

void checkScene(const tb::Scene& scene, bool specular, int maxBounces, int paths) {
    const tb::Camera camera(tb::CameraParams{}, 64, 48);
    const tb::RenderContext ctx{scene, camera, maxBounces, {}, 99};
    tb::PathDensities inc, ref;
    int checked = 0, withDelta = 0, withMedium = 0;
    forEachConnection(ctx, specular, paths, 2, [&](int k, const tb::Subpath& cam, const tb::Subpath& light, int s, int t,
                                                    tb::Sampler& rng) {
                const int n = s + t;
                tb::connectionDensities(ctx, light, s, cam, t, inc);
                tb::recomputeDensities(ctx, light, s, cam, t, ref);
                EXPECT_EQ(inc.n, ref.n);
                if (inc.n != ref.n) return false;
                bool anyDelta = false;
                for (int i = 0; i < n; ++i) {
                    EXPECT_EQ(inc.delta[i], ref.delta[i]) << "vertex " << i << " of (s,t)=(" << s << "," << t << ")";
                    anyDelta |= ref.delta[i];
                    EXPECT_NEAR(inc.pL[i], ref.pL[i], 1e-5f * std::fabs(ref.pL[i]))
                        << "pL[" << i << "] of (s,t)=(" << s << "," << t << ") path " << k;
                    EXPECT_NEAR(inc.pC[i], ref.pC[i], 1e-5f * std::fabs(ref.pC[i]))
                        << "pC[" << i << "] of (s,t)=(" << s << "," << t << ") path " << k;
                }
                withDelta += anyDelta;
                bool anyMedium = false;
                for (int i = 0; i < s; ++i) anyMedium |= light.v[i].inMedium();
                for (int i = 0; i < t; ++i) anyMedium |= cam.v[i].inMedium();
                withMedium += anyMedium;
                // Weights of all valid strategies with non-zero density sum to 1 and
                // equal p_i^beta / sum_j p_j^beta (balance and power heuristics).
                std::vector<double> p(n + 1, 1.0);
                for (int i = 0; i <= n; ++i)
                    for (int j = 0; j < n; ++j) p[i] *= j < i ? ref.pL[j] : ref.pC[j];
                for (float beta : {1.0f, 2.0f}) {
                    double denom = 0, sum = 0;
                    for (int i = 0; i <= n; ++i)
                        if (tb::strategyValid(ref, i)) denom += std::pow(p[i], beta);
                    for (int i = 0; i <= n; ++i) {
                        if (!tb::strategyValid(ref, i) || p[i] == 0) continue;
                        const double w = tb::misWeight(ref, i, beta);
                        EXPECT_NEAR(w, std::pow(p[i], beta) / denom, 1e-4) << "strategy " << i << " of (s,t)=(" << s << "," << t << ")";
                        sum += w;
                    }
                    EXPECT_NEAR(sum, 1.0, 1e-4) << "(s,t)=(" << s << "," << t << ") beta " << beta;
                    // Variance-aware MIS: densities scaled by c_i (variance_mis.h), c in [1, 1e6].
                    std::vector<float> c(n);
                    for (float& ci : c) ci = std::exp(float(rng.rng().uniform()) * 13.8f);
                    double cden = 0, csum = 0;
                    for (int i = 0; i <= n; ++i)
                        if (tb::strategyValid(ref, i)) cden += std::pow(p[i] * (i < n ? c[i] : 1.0), beta);
                    for (int i = 0; i <= n; ++i) {
                        if (!tb::strategyValid(ref, i) || p[i] == 0) continue;
                        const double w = tb::misWeight(ref, i, beta, c.data());
                        EXPECT_NEAR(w, std::pow(p[i] * (i < n ? c[i] : 1.0), beta) / cden, 1e-4)
                            << "scaled strategy " << i << " of (s,t)=(" << s << "," << t << ")";
                        csum += w;
                    }
                    EXPECT_NEAR(csum, 1.0, 1e-4) << "scaled (s,t)=(" << s << "," << t << ") beta " << beta;
                }
                EXPECT_GT(p[s], 0.0) << "the sampled strategy has zero density";
                EXPECT_TRUE(tb::strategyValid(ref, s));
                ++checked;
                return !::testing::Test::HasFailure();
    });
    if (::testing::Test::HasFailure()) return;
    EXPECT_GT(checked, 1000) << "too few connections exercised";
    if (specular) {
        EXPECT_GT(withDelta, 100) << "too few paths through mirrors or glass";
    }
    if (scene.features().media) {
        EXPECT_GT(withMedium, 1000) << "too few paths with medium vertices";
    }
}

TEST(BidirectionalDensities, DiffuseScene3) {
    const auto scene = tbtest::loadScene("scene3.geom");
    checkScene(*scene, false, 5, 400);
}

TEST(BidirectionalDensities, MirrorFloorScene2) {
    const auto scene = tbtest::loadScene("scene2.geom");
    checkScene(*scene, true, 5, 400);
}

TEST(BidirectionalDensities, GlassSphereScene5) {
    const auto scene = tbtest::loadScene("scene5.geom");
    checkScene(*scene, true, 6, 600);
}

TEST(BidirectionalDensities, GlassAndMirrorRoom) {
    const auto scene = tbtest::loadScene(glassMirrorRoom(), true);
    checkScene(*scene, true, 7, 600);
}

// A strategy that would connect at a delta vertex is never valid, and the
// remaining weights still sum to one.
// Medium vertices (phase functions, sigma_t and the mean-cell transmittance
// in the densities): the seed's dense cloud under its small luminaire, and
// the glass-and-mirror room with two boxes of medium side by side
// (forward and backward scattering) that paths cross on their way to
// and from the delta surfaces.
TEST(BidirectionalDensities, MediumVerticesCloudSmall) { checkScene(*tbtest::loadScene("cloud_small.geom"), false, 6, 300); }
TEST(BidirectionalDensities, MediumVerticesWithGlassAndMirror) {
    const std::string room = glassMirrorRoom() + "v -2 0.2 -2  0 2.6 2  const 0.8 0.9 0.6\nv 0 0.2 -2  2 2.6 2  const 1.5 0.8 -0.3\n";
    checkScene(*tbtest::loadScene(room, true), true, 7, 300);
}

TEST(MisWeight, DeltaVerticesExcludeTheirConnections) {
    tb::PathDensities d;
    d.n = 5;
    const float pL[5] = {0.3f, 0.8f, 1.2f, 0.5f, 0.0f}, pC[5] = {0.9f, 0.4f, 2.0f, 0.7f, 1.0f};
    for (int i = 0; i < 5; ++i) d.pL[i] = pL[i], d.pC[i] = pC[i];
    d.delta[2] = true;
    EXPECT_TRUE(tb::strategyValid(d, 0));
    EXPECT_TRUE(tb::strategyValid(d, 1));
    EXPECT_FALSE(tb::strategyValid(d, 2));
    EXPECT_FALSE(tb::strategyValid(d, 3));
    EXPECT_TRUE(tb::strategyValid(d, 4));
    // Explicit products p_s = prod_{i<s} pL[i] * prod_{i>=s} pC[i] (power heuristic).
    double p[6];
    for (int s = 0; s <= 5; ++s) {
        p[s] = 1;
        for (int i = 0; i < 5; ++i) p[s] *= i < s ? pL[i] : pC[i];
    }
    double denom = 0;
    for (int s : {0, 1, 4}) denom += p[s] * p[s];
    for (int s : {0, 1, 4}) EXPECT_NEAR(tb::misWeight(d, s, 2), p[s] * p[s] / denom, 1e-6) << s;
}

// A path with two coincident medium vertices (a free flight shorter than
// float spacing: bdpt on cloud.geom at 96 x 72 met one at pixel (49, 46),
// sample 45) has densities 0 / 0 (NaN) and 1 / 0 (inf) where its segment has
// no direction. Every weight must stay a number in [0, 1] (weightFinite):
// the densities of that path's camera vertex 0 and light vertex 3 were NaN,
// and inf, here with finite neighbours, for every strategy and both weight forms.
TEST(MisWeight, NonFiniteDensitiesGiveFiniteWeights) {
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    for (const float bad : {nan, inf}) {
        tb::PathDensities d;
        d.n = 7;
        const float pL[7] = {1.0f, 0.11f, 0.7f, bad, 15.1f, 0.058f, 0.0f}, pC[7] = {bad, 0.4f, 8.8f, 154.3f, 0.39f, 0.011f, 1.0f};
        for (int i = 0; i < 7; ++i) d.pL[i] = pL[i], d.pC[i] = pC[i], d.medium[i] = i >= 1 && i <= 4;
        tb::VcmMis mis;
        mis.eta = 0.3f, mis.etaVolume = 0.02f;
        for (int s = 0; s < 7; ++s)
            for (float exponent : {1.0f, 2.0f}) {
                const float w = tb::misWeight(d, s, exponent);
                EXPECT_TRUE(w >= 0 && w <= 1) << "misWeight s=" << s << " exponent " << exponent << " bad " << bad << ": " << w;
                mis.exponent = exponent;
                const float we = tb::explicitMisWeight(d, false, s, mis, nullptr);
                EXPECT_TRUE(we >= 0 && we <= 1) << "explicit s=" << s << " bad " << bad << ": " << we;
                if (s >= 1 && s <= 5) {
                    const float wm = tb::explicitMisWeight(d, true, s, mis, nullptr);
                    EXPECT_TRUE(wm >= 0 && wm <= 1) << "explicit merge " << s << " bad " << bad << ": " << wm;
                }
            }
    }
    EXPECT_EQ(tb::weightFinite(std::numeric_limits<float>::quiet_NaN()), 0.0f);
    EXPECT_EQ(tb::weightFinite(0.25f), 0.25f);
}

// Directly seen emission (integrators/bidirectional/emission_mis.h). For every two-vertex path
// bdpt or lt samples, by (0, 2) (a camera ray hits a luminaire) or by (1, 1)
// (a light point splatted), the two weights sum to one in every mode and for
// any kappa; veach is misWeight; footprint gives (1, 1) lambda / (lambda + kappa)
// with lambda = pL[0] / pC[0]. Densities recomputed from scratch; seeds: RNG
// streams of seed 98.
TEST(TwoVertexWeights, SumToOneInEveryModeAndKappa) {
    using tb::EmissionMode;
    for (const char* name : {"scene1.geom", "scene3.geom"}) {
        const auto scene = tbtest::loadScene(name);
        const tb::Camera camera(tb::CameraParams{}, 64, 48);
        const tb::RenderContext ctx{*scene, camera, 5, {}, 98};
        tb::Subpath cam, light;
        tb::PathDensities d;
        int byCamera = 0, byLight = 0;
        for (int k = 0; k < 20000; ++k) {
            tb::Sampler rng(tb::SamplerKind::Independent, 98, uint64_t(k), 0);
            const float x = rng.rng().uniform() * 64, y = rng.rng().uniform() * 48;
            tb::cameraSubpath(ctx, x, y, rng, 2, false, cam);
            tb::lightSubpath(ctx, rng, 1, false, light);
            for (int s = 0; s <= 1; ++s) {
                if (s == 0) {
                    if (cam.size < 2 || tb::emittedRadiance(*cam.v[1].material, cam.v[1].ng, cam.v[1].wo) <= 0) continue;
                    tb::recomputeDensities(ctx, light, 0, cam, 2, d);
                    ++byCamera;
                } else {
                    if (light.size < 1 || !(tb::connectToCamera(ctx, light, 1).value > 0)) continue;
                    tb::recomputeDensities(ctx, light, 1, cam, 1, d);
                    ++byLight;
                }
                ASSERT_EQ(d.n, 2);
                ASSERT_GT(d.pL[0], 0.0f);
                ASSERT_GT(d.pC[0], 0.0f);
                const double lambda = double(d.pL[0]) / d.pC[0];
                for (EmissionMode m : {EmissionMode::Veach, EmissionMode::Camera, EmissionMode::Light, EmissionMode::Footprint})
                    for (float beta : {1.0f, 2.0f})
                        for (float kappa : {1.0f, 1.7f, 40.0f, INFINITY}) {
                            const double w0 = tb::twoVertexWeight(d, 0, m, beta, kappa);
                            const double w1 = tb::twoVertexWeight(d, 1, m, beta, kappa);
                            const std::string what = std::string(tb::emissionModeName(m)) + " kappa " + std::to_string(kappa);
                            EXPECT_NEAR(w0 + w1, 1.0, 1e-6) << what;
                            EXPECT_GE(w0, 0.0) << what;
                            EXPECT_GE(w1, 0.0) << what;
                            if (m == EmissionMode::Veach) {
                                EXPECT_NEAR(w1, tb::misWeight(d, 1, beta), 1e-7) << what;
                                EXPECT_NEAR(w1, std::pow(lambda, beta) / (1 + std::pow(lambda, beta)), 1e-5) << what;
                            }
                            if (m == EmissionMode::Camera) {
                                EXPECT_EQ(w0, 1.0);
                            }
                            if (m == EmissionMode::Light) {
                                EXPECT_EQ(w1, 1.0);
                            }
                            if (m == EmissionMode::Footprint) {
                                EXPECT_NEAR(w1, std::isinf(kappa) ? 0.0 : lambda / (lambda + kappa), 1e-6) << what;
                            }
                        }
                if (::testing::Test::HasFailure()) return;
            }
        }
        EXPECT_GT(byCamera, 100) << name;
        EXPECT_GT(byLight, 300) << name;
    }
}

// The footprint model's premise: lambda = pL[0] / pC[0], averaged over the
// pixel in the camera's measure, is the expected number of (1, 1) splats that
// land in the pixel per pass (W H light paths). Counted over 400 passes on a
// scene1 ceiling pixel (lambda ~ 5) and on scene4's fixture seen edge-on
// (lambda ~ 1400); tolerance 4 sigma of the (Poisson) count plus twice the
// change of the midpoint average from 32 x 32 to 64 x 64 points (its error
// estimate: the sliver's edge). Seed: RNG streams of seed 97.
TEST(TwoVertexWeights, LambdaIsTheExpectedSplatCountPerPixel) {
    for (const char* name : {"scene1.geom", "scene4.geom"}) {
        const auto scene = tbtest::loadScene(name);
        const int W = 64, H = 48;
        const tb::Camera camera(tb::CameraParams{}, W, H);
        const tb::RenderContext ctx{*scene, camera, 5, {}, 97};
        tb::EmissionFootprint fp;
        fp.build(*scene, camera);
        // The pixel seeing the most emission (by probe count): the ceiling, or the fixture's sliver.
        int best = -1, bestHits = 0;
        for (int p = 0; p < W * H; ++p) {
            int hits = 0;
            for (int k = 0; k < 16; ++k) {
                const tb::Ray r = camera.generateRay(float(p % W) + (float(k % 4) + 0.5f) / 4, float(p / W) + (float(k / 4) + 0.5f) / 4);
                const auto h = scene->intersect(r);
                hits += h && tb::emittedRadiance(scene->material(h->prim), h->ng, -r.d) > 0;
            }
            if (hits > bestHits) best = p, bestHits = hits;
        }
        ASSERT_GE(best, 0);
        const int px = best % W, py = best / W;
        // E[splats per pass] = mean over the pixel of lambda (0 where no emission is seen).
        tb::Subpath cam, light;
        tb::PathDensities d;
        tb::Sampler unused(tb::SamplerKind::Independent, 0, 0, 0);
        auto meanLambda = [&](int g) {
            double sum = 0;
            for (int k = 0; k < g * g; ++k) {
                tb::cameraSubpath(ctx, float(px) + (float(k % g) + 0.5f) / float(g),
                                  float(py) + (float(k / g) + 0.5f) / float(g), unused, 2, false, cam);
                if (cam.size < 2 || tb::emittedRadiance(*cam.v[1].material, cam.v[1].ng, cam.v[1].wo) <= 0) continue;
                tb::recomputeDensities(ctx, light, 0, cam, 2, d);
                sum += double(d.pL[0]) / d.pC[0];
            }
            return sum / (g * g);
        };
        const double expected = meanLambda(64), quadratureError = std::fabs(expected - meanLambda(32));
        ASSERT_GT(expected, 0.5) << name;
        const int passes = 400;
        int64_t count = 0;
        for (int pass = 0; pass < passes; ++pass)
            for (int i = 0; i < W * H; ++i) {
                tb::Sampler rng(tb::SamplerKind::Independent, 97, uint64_t(i), uint64_t(pass));
                tb::lightSubpath(ctx, rng, 1, false, light);
                if (light.size < 1) continue;
                const tb::CameraSplat c = tb::connectToCamera(ctx, light, 1);
                count += c.value > 0 && int(c.x) == px && int(c.y) == py;
            }
        const double mean = double(passes) * expected;
        EXPECT_NEAR(double(count), mean, 4 * std::sqrt(mean) + 2 * passes * quadratureError)
            << name << " pixel (" << px << ", " << py << ") lambda " << expected;
        // The table: the ceiling pixel is camera-only; scene4's sliver is an edge.
        const float kap = fp.kappa(float(px) + 0.5f, float(py) + 0.5f);
        if (std::string(name) == "scene1.geom") EXPECT_TRUE(std::isinf(kap)) << kap;
        else EXPECT_TRUE(kap > 1 && std::isfinite(kap)) << kap;
    }
}

// kappa = m2 / (m2 - m1^2): 1 / (1 - c) for a luminaire of one radiance covering
// a fraction c of the pixel, inf when it covers all of it, 1 when none.
TEST(TwoVertexWeights, FootprintKappaFromCoverage) {
    for (double c : {0.1, 0.25, 0.5, 0.9}) {
        const double Le = 1800;
        EXPECT_NEAR(tb::footprintKappa(c * Le, c * Le * Le), 1 / (1 - c), 1e-4 / (1 - c)) << c;
    }
    EXPECT_TRUE(std::isinf(tb::footprintKappa(0.5, 0.25)));
    EXPECT_EQ(tb::footprintKappa(0, 0), 1.0f);
    const auto scene = tbtest::loadScene("scene1.geom");
    tb::EmissionFootprint fp;
    fp.build(*scene, tb::Camera(tb::CameraParams{}, 64, 48));
    EXPECT_GT(fp.pixelsCameraOnly(), 200);  // the ceiling's interior
    EXPECT_GT(fp.pixelsMixed(), 20);        // its edge against the walls
    EXPECT_LT(fp.pixelsMixed(), 200);
}

}  // namespace

// Variance-aware MIS statistics: a camera strategy's scale is kappa = m2 / (m2 - m1^2)
// from the sums, t = 1 and strategies not seen keep 1, and nothing adapts
// before kFirstUse passes.
TEST(VarianceMis, ScalesAreInverseVariancesOfTheStrategies) {
    tb::VarianceMis vm;
    vm.init(20, 17, 5);  // blocks of 16: 2 x 2, the last ones partial; paths of 3-5 vertices
    std::vector<double> stats(vm.slots(), 0.0);
    // Slots are distinct and in range.
    std::vector<int> used(vm.slots(), 0);
    for (float y : {0.5f, 16.5f})
        for (float x : {0.5f, 19.5f})
            for (int n = 3; n <= 5; ++n)
                for (int s = 0; s < n; ++s)
                    for (int k = 0; k < 2; ++k) {
                        const int64_t i = vm.slot(x, y, n, s, k);
                        ASSERT_GE(i, 0);
                        ASSERT_LT(i, int64_t(vm.slots()));
                        ++used[size_t(i)];
                    }
    for (int u : used) EXPECT_EQ(u, 1);
    EXPECT_EQ(vm.slot(0.5f, 0.5f, 2, 0, 0), -1);
    EXPECT_EQ(vm.slot(0.5f, 0.5f, 6, 0, 0), -1);
    // Block (0, 0): 256 pixels, 3-vertex paths. s = 0: constant v = 0.5 (V = 0,
    // the furnace); s = 1: v = 1 or 0 with equal odds (m2 = 1/2, V = 1/4); s = 2
    // (t = 1): splats of v = 2 at 1/8 per pixel-pass (ignored: c = 1).
    const double passes = 4, N = 256 * passes;
    auto put = [&](int s, double sum, double sum2) {
        stats[size_t(vm.slot(1, 1, 3, s, 0))] = sum;
        stats[size_t(vm.slot(1, 1, 3, s, 1))] = sum2;
    };
    put(0, 0.5 * N, 0.25 * N);
    put(1, 0.5 * N, 0.5 * N);
    put(2, 0, 4 * N / 8);
    // 4-vertex paths: only s = 1 seen (m2 = 3, V = 2); the others keep 1.
    // 5-vertex paths: only t = 1 seen: nothing to adapt.
    stats[size_t(vm.slot(1, 1, 5, 4, 1))] = N;
    stats[size_t(vm.slot(1, 1, 4, 1, 0))] = N;
    stats[size_t(vm.slot(1, 1, 4, 1, 1))] = 3 * N;
    vm.update(stats, 1);
    EXPECT_EQ(vm.scales(1, 1, 3), nullptr) << "adapted before kFirstUse passes";
    vm.update(stats, int64_t(passes));
    const float* c = vm.scales(1, 1, 3);
    ASSERT_NE(c, nullptr);
    EXPECT_FLOAT_EQ(c[2], 1.0f);         // t = 1
    EXPECT_FLOAT_EQ(c[1], 2.0f);         // (1/2) / (1/4)
    EXPECT_FLOAT_EQ(c[0], 1e6f);         // V = 0, clamped to 1e-6 of m2
    const float* c4 = vm.scales(1, 1, 4);
    ASSERT_NE(c4, nullptr);
    for (int s = 0; s < 4; ++s) EXPECT_FLOAT_EQ(c4[s], s == 1 ? 1.5f : 1.0f) << "s = " << s;
    EXPECT_EQ(vm.scales(1, 1, 5), nullptr) << "only splats seen: plain heuristic";
    EXPECT_EQ(vm.scales(18, 1, 3), nullptr) << "another block";
    EXPECT_EQ(vm.blocksAdapted(), 1);
}

// Vertex connection and merging (integrators/bidirectional/vcm_mis.h): the
// recursive weights of every strategy of a path, each connection (s, t) and
// each merge at an interior non-delta vertex, equal the explicit
// p^beta / sum p^beta with p_s = prod_{i<s} pL[i] prod_{i>=s} pC[i] and
// p_VM,i = p_i pL[i] eta (double), and sum to 1. The paths are those bdpt's
// connections form (non-zero contribution); each strategy is evaluated on the
// split of the path it would be sampled from: the light subpath x_0..x_{s-1}
// (x_0..x_i for a merge) and the camera subpath x_{n-1}..x_s (..x_i), with the
// subpaths' stored densities from the full path's. eta spans merges that
// hardly count to merges that dominate; connect = false is bpm; firstHitOnly
// merges only where x_{i+1} .. x_{n-2} are delta. With vcm's light choices
// (lightChoice) strategy s = 1's density is p_1 = pL0s1 prod_{j>=1} pC[j],
// pL0s1 from the spatial light sampler at x_1, and pL[0] of every other
// strategy and merge the image-driven emission's; the light subpaths start
// from that emission too. Tolerance 1e-5 absolute: the weights are floats
// from float densities, each term a product of at most 2n float ratios
// (relative error about 2n 6e-8 = 1e-6 for n = 8), and w = 1 / (1 + S) moves
// by at most w (1 - w) <= 1/4 of S's relative error; observed at most 1.4e-7.
// Seeds: RNG streams 0..N-1 of seed 77.
namespace {

constexpr double kWeightTol = 1e-5;

tb::Subpath splitSubpath(const tb::RenderContext& ctx, const std::vector<const tb::PathVertex*>& x, const tb::PathDensities& d,
                         int from, int to, bool lightSide) {
    tb::Subpath sp;
    const int step = from <= to ? 1 : -1;
    for (int i = from;; i += step) {
        tb::PathVertex v = *x[i];
        const int k = sp.size;
        v.pdfFwd = lightSide ? d.pL[i] : d.pC[i];
        v.pdfRev = lightSide ? d.pC[i] : d.pL[i];
        v.delta = d.delta[i];
        if (i == 0) v.type = tb::PathVertex::Type::Light;  // the camera path's luminaire hit, as a light endpoint
        v.pdfS1 = i == 0 && lightSide ? d.pL0s1 : -1.0f;  // strategy 1's own density of x_0 (vcm's light sampler)
        if (k >= 1) v.wo = tb::normalize(x[i - step]->p - v.p);
        v.Tprev = k >= 1 ? tb::segmentT(ctx, *x[i - step], v) : 1.0f;  // to this subpath's previous vertex (the densities reuse it)
        sp.v[k] = v;
        ++sp.size;
        if (i == to) break;
    }
    return sp;
}

// The reverse densities of a subpath's last two vertices depend on the other
// subpath; a subpath traced on its own has others there. Poisoned, so that a
// weight that reads them instead of evaluating them across the join fails.
void forgetAcrossTheJoin(tb::Subpath& sp) {
    for (int k = std::max(0, sp.size - 2); k < sp.size; ++k) sp.v[k].pdfRev = 1e6f;
}

void checkVcmWeights(const tb::Scene& scene, bool specular, int maxBounces, int paths, bool lightChoice = false) {
    const tb::Camera camera(tb::CameraParams{}, 64, 48);
    const tb::RenderContext ctx{scene, camera, maxBounces, {}, 77};
    // vcm's light choices: s = 1 by the spatial sampler, light subpaths by the image-driven emission.
    std::unique_ptr<tb::LightSampler> lights;
    std::unique_ptr<tb::EmissionDistribution> emission;
    if (lightChoice) {
        ASSERT_GT(scene.lightCount(), 1);
        lights = std::make_unique<tb::LightSampler>(scene, tb::LightSamplerKind::Spatial);
        emission = tb::imageDrivenEmission(ctx, *lights, 4096, 0.1f);
        ASSERT_EQ(emission->kind(), tb::EmissionKind::Image);
    }
    tb::PathDensities ref, dd;
    int checked = 0, merges = 0, withDelta = 0, s1Differs = 0, volumeMerges = 0, correlated = 0;
    double worst = 0;  // largest |recursive - explicit product| seen
    forEachConnection(ctx, specular, paths, 3, [&](int k, const tb::Subpath& cam, const tb::Subpath& light, int s, int t,
                                                    tb::Sampler& rng) {
                const int n = s + t;
                tb::recomputeDensities(ctx, light, s, cam, t, ref);
                std::vector<const tb::PathVertex*> xs(n);
                for (int i = 0; i < n; ++i) xs[i] = i < s ? &light.v[i] : &cam.v[n - 1 - i];
                if (lightChoice) {
                    // Vertex 0: the emission distribution's density (s = 0, s >= 2, merges) and the
                    // light sampler's from x_1 (s = 1), as vcm_mis.h defines them.
                    ref.pL[0] = emission->pdfA(xs[0]->prim);
                    ref.pL0s1 = lights->pdfA(xs[1]->p, xs[1]->ng, xs[0]->prim);
                    s1Differs += std::fabs(ref.pL0s1 - ref.pL[0]) > 0.1f * ref.pL[0];
                }
                bool anyDelta = false;
                for (int i = 0; i < n; ++i) anyDelta |= ref.delta[i];
                withDelta += anyDelta;
                // p: the products with pL[0] (merges use them); pc: the connections' own, p_1 with pL0s1.
                std::vector<double> p(n, 1.0), pc(n, 1.0);
                for (int i = 0; i < n; ++i)
                    for (int j = 0; j < n; ++j) {
                        p[i] *= j < i ? ref.pL[j] : ref.pC[j];
                        pc[i] *= j == 0 && i == 1 && lightChoice ? ref.pL0s1 : j < i ? ref.pL[j] : ref.pC[j];
                    }
                for (float beta : {1.0f, 2.0f})
                    for (float eta : {0.0f, 0.05f, 3.0f, 400.0f})
                        for (int variant = 0; variant < 4; ++variant) {
                            // 0 vcm, 1 bpm (nee=false: no connections), 2 vcm merging at the first non-delta
                            // camera vertex only, 3 bpm with next-event estimation (s = 1, t >= 2, its own x_0)
                            const bool connect = variant == 0 || variant == 2, firstHit = variant == 2, nee = variant != 1;
                            if (eta == 0 && variant != 0) continue;
                            tb::VcmMis mis;
                            mis.exponent = beta, mis.eta = eta, mis.connect = connect, mis.nee = nee, mis.firstHitOnly = firstHit;
                            // Medium vertices merge in 3-D balls, with an eta of their own.
                            mis.etaVolume = 0.37f * eta;
                            // vcm's light_subpaths = 3 at eta 3: strategy t = 1 (n >= 3) counted 3 times.
                            mis.splatPaths = eta == 3.0f && connect ? 3.0f : 1.0f;
                            std::vector<double> pcm = pc;
                            if (n >= 3) pcm[n - 1] *= mis.splatPaths;
                            auto etaOf = [&](int i) { return double(mis.etaAt(ref.medium[i])); };
                            mis.lights = nee ? lights.get() : nullptr;  // bpm with nee=false has no strategy s = 1
                            mis.emission = emission.get();
                            auto vcValid = [&](int i) {
                                return tb::strategyValid(ref, i) && (connect || i == 0 || (nee && i == 1 && n >= 3));
                            };
                            auto vmValid = [&](int i) {
                                if (!(eta > 0 && i >= 1 && i <= n - 2 && !ref.delta[i])) return false;
                                for (int j = i + 1; firstHit && j <= n - 2; ++j)
                                    if (!ref.delta[j]) return false;
                                return true;
                            };
                            double denom = 0;
                            for (int i = 0; i < n; ++i) {
                                if (vcValid(i)) denom += std::pow(pcm[i], beta);
                                if (vmValid(i)) denom += std::pow(p[i] * ref.pL[i] * etaOf(i), beta);
                            }
                            double sum = 0;
                            float DL[tb::kMaxPathVertices], DC[tb::kMaxPathVertices];
                            const std::string what = "(s,t)=(" + std::to_string(s) + "," + std::to_string(t) + ") beta " +
                                                     std::to_string(beta) + " eta " + std::to_string(eta) +
                                                     (connect ? "" : nee ? " bpm+nee" : " bpm") + (firstHit ? " first-hit" : "") +
                                                     " path " + std::to_string(k);
                            for (int i = 0; i < n; ++i) {
                                if (vcValid(i) && pc[i] > 0) {
                                    tb::Subpath L = i > 0 ? splitSubpath(ctx, xs, ref, 0, i - 1, true) : tb::Subpath{};
                                    tb::Subpath C = splitSubpath(ctx, xs, ref, n - 1, i, false);
                                    forgetAcrossTheJoin(L), forgetAcrossTheJoin(C);
                                    tb::subpathMisSums(L, true, mis, DL);
                                    tb::subpathMisSums(C, false, mis, DC);
                                    if (firstHit) {
                                        // merge=first has no merge on the light side: the light sums
                                        // of a pixel that merges and of one that does not (eta = 0,
                                        // merge_choice.h) are the same, so vcm keeps one array.
                                        tb::VcmMis off = mis;
                                        off.eta = 0;
                                        float DL0[tb::kMaxPathVertices];
                                        tb::subpathMisSums(L, true, off, DL0);
                                        for (int q = 0; q < L.size; ++q) EXPECT_EQ(DL[q], DL0[q]) << "light sum " << q << " of " << what;
                                    }
                                    const double w = tb::connectionMisWeight(ctx, L, DL, i, C, DC, n - i, mis);
                                    const double expected = std::pow(pcm[i], beta) / denom;
                                    EXPECT_NEAR(w, expected, kWeightTol) << "connection " << i << " of " << what;
                                    worst = std::max(worst, std::fabs(w - expected));
                                    // The explicit form on the densities vcm assembles (connectionDensities, vertex0Densities).
                                    tb::connectionDensities(ctx, L, i, C, n - i, dd);
                                    tb::vertex0Densities(L, i, C, n - i, mis, dd);
                                    EXPECT_NEAR(tb::explicitMisWeight(dd, false, i, mis, nullptr), expected, kWeightTol)
                                        << "explicit connection " << i << " of " << what;
                                    sum += w;
                                }
                                if (vmValid(i) && p[i] > 0) {
                                    tb::Subpath L = splitSubpath(ctx, xs, ref, 0, i, true);
                                    tb::Subpath C = splitSubpath(ctx, xs, ref, n - 1, i, false);
                                    forgetAcrossTheJoin(L), forgetAcrossTheJoin(C);
                                    tb::subpathMisSums(L, true, mis, DL);
                                    tb::subpathMisSums(C, false, mis, DC);
                                    const int j = n - 1 - i;  // the merge vertex in the camera subpath
                                    const double w = tb::mergeMisWeight(L.v[i - 1], L.v[i], DL[i - 1], C.v[j - 1], C.v[j],
                                                                        DC[j - 1], ctx, mis);
                                    EXPECT_NEAR(w, std::pow(p[i] * ref.pL[i] * etaOf(i), beta) / denom, kWeightTol)
                                        << "merge at " << i << " of " << what;
                                    worst = std::max(worst, std::fabs(w - std::pow(p[i] * ref.pL[i] * etaOf(i), beta) / denom));
                                    // The explicit form on the densities the merge assembles.
                                    tb::PathDensities md;
                                    tb::mergeDensities(ctx, L.v.data(), i, C, j, md);
                                    for (int q = 0; q < n; ++q) {
                                        EXPECT_NEAR(md.pL[q], ref.pL[q], 1e-5f * std::fabs(ref.pL[q])) << "merge pL[" << q << "] " << what;
                                        EXPECT_NEAR(md.pC[q], ref.pC[q], 1e-5f * std::fabs(ref.pC[q])) << "merge pC[" << q << "] " << what;
                                    }
                                    EXPECT_NEAR(tb::explicitMisWeight(md, true, i, mis, nullptr), std::pow(p[i] * ref.pL[i] * etaOf(i), beta) / denom, kWeightTol)
                                        << "explicit merge at " << i << " of " << what;
                                    sum += w;
                                    ++merges;
                                    volumeMerges += ref.medium[i];
                                }
                            }
                            EXPECT_NEAR(sum, 1.0, kWeightTol) << what;
                            // Connection densities scaled by c in [1, 1e6] (variance-aware MIS), merges by 1.
                            std::vector<float> c(n);
                            for (float& ci : c) ci = std::exp(float(rng.rng().uniform()) * 13.8f);
                            double cden = 0, csum = 0;
                            for (int i = 0; i < n; ++i) {
                                if (vcValid(i)) cden += std::pow(pcm[i] * c[i], beta);
                                if (vmValid(i)) cden += std::pow(p[i] * ref.pL[i] * etaOf(i), beta);
                            }
                            for (int i = 0; i < n; ++i) {
                                if (vcValid(i) && pc[i] > 0) {
                                    const double w = tb::explicitMisWeight(ref, false, i, mis, c.data());
                                    EXPECT_NEAR(w, std::pow(pcm[i] * c[i], beta) / cden, kWeightTol) << "scaled connection " << i << " of " << what;
                                    csum += w;
                                }
                                if (vmValid(i) && p[i] > 0) csum += tb::explicitMisWeight(ref, true, i, mis, c.data());
                            }
                            EXPECT_NEAR(csum, 1.0, kWeightTol) << "scaled " << what;
                            if (!(eta > 0)) continue;
                            // Correlation-aware merges (camis, vcm_mis.h): each merge's term times c_i,
                            // worked out here from its definition with N = 1000 light paths (so the
                            // kernel's area eta / N runs from 5e-5 to 0.4 over the etas above).
                            tb::VcmMis cm = mis;
                            cm.correlationPaths = 1000;
                            auto accept = [&](int k) { return etaOf(k) / cm.correlationPaths; };
                            auto shared = [&](double x, int k) { return ref.delta[k] ? 1.0 : std::min(x, 1.0); };
                            std::vector<double> cc(n, 1.0);
                            for (int i = 1; i < n - 2; ++i) {
                                double cam = 1, lig = std::min(ref.pL[0] * accept(0) * accept(0), 1.0);
                                for (int k = i; k <= n - 2; ++k) cam *= shared(ref.pC[k] * accept(k), k);
                                for (int k = 1; k <= i; ++k) lig *= shared(ref.pL[k] * accept(k), k);
                                if (cam > 0 || lig > 0) cc[i] = std::max(cam / (cam + lig - cam * lig), 1.0 / cm.correlationPaths);
                            }
                            double caden = 0, casum = 0;
                            for (int i = 0; i < n; ++i) {
                                if (vcValid(i)) caden += std::pow(pcm[i], beta);
                                if (vmValid(i)) caden += std::pow(p[i] * ref.pL[i] * etaOf(i) * cc[i], beta);
                            }
                            for (int i = 0; i < n; ++i) {
                                if (vcValid(i) && pc[i] > 0) {
                                    const double w = tb::explicitMisWeight(ref, false, i, cm, nullptr);
                                    EXPECT_NEAR(w, std::pow(pcm[i], beta) / caden, kWeightTol) << "camis connection " << i << " of " << what;
                                    casum += w;
                                }
                                if (vmValid(i) && p[i] > 0) {
                                    const double w = tb::explicitMisWeight(ref, true, i, cm, nullptr);
                                    EXPECT_NEAR(w, std::pow(p[i] * ref.pL[i] * etaOf(i) * cc[i], beta) / caden, kWeightTol)
                                        << "camis merge at " << i << " of " << what;
                                    casum += w;
                                    correlated += cc[i] < 0.9;
                                }
                            }
                            EXPECT_NEAR(casum, 1.0, kWeightTol) << "camis " << what;
                        }
                ++checked;
                return !::testing::Test::HasFailure();
    }, emission.get());
    if (::testing::Test::HasFailure()) return;
    EXPECT_GT(checked, 500) << "too few paths exercised";
    EXPECT_GT(merges, 1000) << "too few merges exercised";
    // camis must move some merges' weight, or its check above tests only c = 1.
    EXPECT_GT(correlated, merges / 20) << "camis's c_i below 0.9 on too few merges";
    if (scene.features().media) {
        EXPECT_GT(volumeMerges, 300) << "too few merges at medium vertices";
    }
    if (specular) {
        EXPECT_GT(withDelta, 50) << "too few paths through mirrors or glass";
    }
    // The light sampler's density must differ from the emission's on many paths, or c = 1 tests nothing.
    if (lightChoice) {
        EXPECT_GT(s1Differs, checked / 4) << "pL0s1 close to pL[0] on most paths";
    }
    std::printf("%d paths, %d merges checked (%d with pL0s1 off pL[0] by > 10%%; camis: %d merge terms with c < 0.9), largest deviation %.2g\n",
                checked, merges, s1Differs, correlated, worst);
}

}  // namespace

TEST(VcmMisWeights, DiffuseScene3) { checkVcmWeights(*tbtest::loadScene("scene3.geom"), false, 5, 200); }
TEST(VcmMisWeights, MirrorFloorScene2) { checkVcmWeights(*tbtest::loadScene("scene2.geom"), true, 5, 200); }
TEST(VcmMisWeights, GlassSphereScene5) { checkVcmWeights(*tbtest::loadScene("scene5.geom"), true, 6, 300); }
// Medium vertices: connections through and merges in 3-D inside the medium
// (eta of their own), the cloud under its small luminaire and two boxes of
// medium in the glass-and-mirror room.
TEST(VcmMisWeights, MediumVerticesCloudSmall) { checkVcmWeights(*tbtest::loadScene("cloud_small.geom"), false, 6, 200); }
TEST(VcmMisWeights, MediumVerticesWithGlassAndMirror) {
    const std::string room = glassMirrorRoom() + "v -2 0.2 -2  0 2.6 2  const 0.8 0.9 0.6\nv 0 0.2 -2  2 2.6 2  const 1.5 0.8 -0.3\n";
    checkVcmWeights(*tbtest::loadScene(room, true), true, 7, 300);
}
TEST(VcmMisWeights, GlassAndMirrorRoom) { checkVcmWeights(*tbtest::loadScene(glassMirrorRoom(), true), true, 7, 300); }
// vcm's light parts (vcm_mis.h): strategy s = 1 chooses its luminaire point by
// the spatial light sampler at x_1, every other strategy and merge takes x_0
// from light subpaths started by the image-driven emission (core/lights/image_emission.h),
// on scene8's four lights and scene10's hundred.
TEST(VcmMisWeights, LightSamplerAndImageEmissionScene8) {
    const auto scene = tbtest::loadScene("scene8.geom");
    checkVcmWeights(*scene, scene->features().specular(), 5, 300, true);
}
TEST(VcmMisWeights, LightSamplerAndImageEmissionScene10) {
    const auto scene = tbtest::loadScene("scene10.geom");
    checkVcmWeights(*scene, scene->features().specular(), 5, 300, true);
}

// The per-block choice of merging (integrators/bidirectional/merge_choice.h)
// on synthetic film statistics: a block merges iff V_vcm C_vcm < V_vc C_vc,
// V the mean over its pixels of the variance of the pass's pixel estimate T
// (camera value + splats, from the sums' growth) over m_p^2 + 0.01, C
// counted; no block merges before pass kFirst, every block in the measured
// passes kFirst .. kFirst + kPasses - 1, then the choice is frozen; and it is
// kept only where the whole image gains, vcm's own code's cost counted. Three 16 x 16 blocks of a 48 x 16 image, slots after 5 others;
// every pixel has mean 0.5 and costs 10 rays + 5 per light path (+ 1 query
// and 2 photons for vcm); T alternates mean +- d over the measured passes:
//   0: camera d = 0.5 (vcm) and 1.118 (vc): V ratio 5, cost 15 vs ~19: merges;
//   1: d = 0.5 both: merging only costs: does not;
//   2: vc's camera value constant, its splats +- 1 (vcm: camera +- 0.5): V ratio 4: merges (the splats count).
TEST(MergeChoice, ChoosesFromVarianceTimesCost) {
    using MC = tb::MergeChoice;
    MC mc;
    mc.init(MC::Mode::Moments, 48, 16, 5);
    ASSERT_EQ(mc.slots(), size_t(48 * 16 * MC::kPerPixel));
    EXPECT_EQ(mc.slot(17, 1, 2), uint32_t(5 + (48 + 17) * MC::kPerPixel + 2));
    std::vector<double> stats(5 + mc.slots(), 0.0);
    double dVcm[3] = {0.5, 0.5, 0.5}, dVc[3] = {1.118, 0.5, 0.0}, dSplatVc[3] = {0, 0, 1};
    double dVcmLate[3] = {0.5, 0.5, 0.5};  // vcm's d in the second fold (measured passes 4-7)
    auto addPass = [&](std::vector<double>& st, int j) {  // measured pass j: every pixel's contributions
        const double sign = j % 2 == 0 ? 1 : -1;
        for (int y = 0; y < 16; ++y)
            for (int x = 0; x < 48; ++x) {
                const int b = x / 16;
                auto at = [&](int k) -> double& { return st[mc.slot(float(x), float(y), k)]; };
                at(MC::kCamVcm) += 0.5 + sign * (j - MC::kFirst < MC::kPasses / 2 ? dVcm[b] : dVcmLate[b]);
                at(MC::kCamVc) += 0.5 + sign * dVc[b];
                at(MC::kSplatVc) += sign * dSplatVc[b];
                at(MC::kRays) += 10, at(MC::kQueries) += 1, at(MC::kPhotons) += 2;
            }
    };
    auto run = [&](MC& m, double stored) {
        EXPECT_EQ(m.blocksMerging(), 0) << "merging before pass " << MC::kFirst;
        std::vector<double> st(stats.size(), 0.0);
        for (int pass = 1; pass <= MC::kFirst + MC::kPasses; ++pass) {
            EXPECT_EQ(m.collecting(), pass - 1 >= MC::kFirst) << "pass " << pass - 1;
            if (m.collecting()) addPass(st, pass - 1);
            m.update(st, pass, 5, stored);
            // No block merges before the measured passes, every block in them.
            if (pass < MC::kFirst + MC::kPasses) {
                EXPECT_EQ(m.blocksMerging(), pass < MC::kFirst ? 0 : 3) << "chosen before pass " << pass;
            }
        }
        return st;
    };
    stats = run(mc, 100);
    EXPECT_FALSE(mc.collecting());
    EXPECT_EQ(mc.passesUsed(), MC::kPasses);
    EXPECT_TRUE(mc.merges(3, 3));
    EXPECT_FALSE(mc.merges(20, 3));
    EXPECT_TRUE(mc.merges(47, 15));
    EXPECT_EQ(mc.blocksMerging(), 2);
    EXPECT_EQ(mc.map(), "101");
    // Frozen: later sums change nothing.
    std::vector<double> zero(stats.size(), 0.0);
    mc.update(zero, MC::kFirst + MC::kPasses + 1, 5, 100);
    EXPECT_TRUE(mc.merges(3, 3));
    // The map build amortised over the merging pixels: at 1e5 stored vertices
    // per pass (25000 rays) blocks 0 and 2 pay while all three share it, but
    // not once block 1 is out: the fixed point switches both off.
    MC costly;
    costly.init(MC::Mode::Moments, 48, 16, 5);
    run(costly, 1e5);
    EXPECT_FALSE(costly.any());
    // A black image (no variance either way) does not merge.
    MC black;
    black.init(MC::Mode::Moments, 48, 16, 5);
    for (int pass = 1; pass <= MC::kFirst + MC::kPasses; ++pass) black.update(zero, pass, 5, 100);
    EXPECT_EQ(black.blocksMerging(), 0);
    // The image as a whole: block 0 alone gains (V ratio 1.4 against a cost
    // ratio of 18.9 / 15 = 1.26) and would merge, but over the image (V 0.25
    // against 0.283, cost 16.3 against 15) that pays only without vcm's own
    // code's cost (x 1.2): 4.89 >= 4.25, so no block merges (4.08 < 4.25 would).
    dVc[0] = 0.5 * std::sqrt(1.4), dVc[2] = 0.5, dSplatVc[2] = 0;
    MC marginal;
    marginal.init(MC::Mode::Moments, 48, 16, 5);
    run(marginal, 100);
    EXPECT_EQ(marginal.blocksMerging(), 0) << marginal.map();
    // Chosen from the passes it is judged by: block 0's vcm has d = 0.2 in
    // measured passes 0-3 and 0.9 in 4-7 (vc: d = 1; blocks 1 and 2 d = 0.5
    // both, so they do not merge). From all 8 passes its V ratio is 0.425 (the
    // mean of 0.04 and 0.81) against a cost ratio of 1.26: it merges, and over
    // the image (V 0.308 against 0.5, cost 16.3 x 1.2 against 15) the gain is
    // 1.24. But the first fold's choice (block 0: V 0.04) judged by the second
    // fold's moments (0.81) loses, 0.88, and the second fold's chooses
    // nothing: no block merges. (Mutation: with the folds' check dropped, the
    // block merges and this fails.)
    dVc[0] = 1.0, dVc[2] = 0.5, dSplatVc[2] = 0, dVcm[0] = 0.2, dVcmLate[0] = 0.9;
    MC selected;
    selected.init(MC::Mode::Moments, 48, 16, 5);
    run(selected, 100);
    EXPECT_EQ(selected.blocksMerging(), 0) << selected.map();
    EXPECT_NEAR(selected.gain(), 1.24, 0.01);
    EXPECT_NEAR(selected.crossGain(0), 0.88, 0.01);
    EXPECT_EQ(selected.crossGain(1), 0.0);
    // Both folds alike (d = 0.2 in each): the choice holds out of sample too.
    dVcmLate[0] = 0.2;
    MC consistent;
    consistent.init(MC::Mode::Moments, 48, 16, 5);
    run(consistent, 100);
    EXPECT_EQ(consistent.map(), "100");
    EXPECT_GT(consistent.crossGain(0), 1.0);
    EXPECT_GT(consistent.crossGain(1), 1.0);
}

TEST(MergeChoice, CheckerAndAlwaysAndBadInput) {
    tb::MergeChoice mc;
    mc.init(tb::MergeChoice::Mode::Checker, 40, 30, 0);  // 3 x 2 blocks, the last ones partial
    EXPECT_EQ(mc.slots(), 0u);
    EXPECT_FALSE(mc.collecting());
    EXPECT_TRUE(mc.merges(0, 0));
    EXPECT_FALSE(mc.merges(16, 0));
    EXPECT_TRUE(mc.merges(39.9f, 0));
    EXPECT_FALSE(mc.merges(0, 29));
    EXPECT_TRUE(mc.merges(20, 20));
    EXPECT_EQ(mc.blocksMerging(), 3);
    mc.init(tb::MergeChoice::Mode::Always, 40, 30, 0);
    EXPECT_EQ(mc.blocksMerging(), 6);
    EXPECT_THROW(tb::MergeChoice::parse("sometimes"), std::invalid_argument);
    EXPECT_EQ(tb::MergeChoice::parse("moments"), tb::MergeChoice::Mode::Moments);
}
