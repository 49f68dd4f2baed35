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

#include "core/subpath.h"
#include "test_util.h"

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

void checkScene(const tb::Scene& scene, bool specular, int maxBounces, int paths) {
    const tb::Camera camera(tb::CameraParams{}, 64, 48);
    const tb::RenderContext ctx{scene, camera, maxBounces, {}, 99};
    tb::Subpath cam, light;
    tb::PathDensities inc, ref;
    int checked = 0, withDelta = 0;
    const int maxV = maxBounces + 2;
    for (int k = 0; k < paths; ++k) {
        tb::Rng rng(99, uint64_t(k), 0);
        const float x = rng.uniform() * 64, y = rng.uniform() * 48;
        tb::cameraSubpath(ctx, x, y, rng, maxV, specular, cam);
        tb::lightSubpath(ctx, rng, maxV - 1, specular, light);
        for (int t = 1; t <= cam.size; ++t)
            for (int s = 0; s <= light.size; ++s) {
                const int n = s + t;
                if (n < 2 || n > maxV || (s == 0 && t == 1)) continue;
                if (s == 0 && !cam.v[t - 1].material->isEmissive()) continue;
                if (s > 0 && (light.v[s - 1].delta || (t > 1 && cam.v[t - 1].delta))) continue;  // not a strategy
                const float value = t == 1 ? tb::connectToCamera(ctx, light, s).value
                                           : tb::connectContribution(ctx, light, s, cam, t);
                if (!(value > 0)) continue;
                tb::connectionDensities(ctx, light, s, cam, t, inc);
                tb::recomputeDensities(ctx, light, s, cam, t, ref);
                ASSERT_EQ(inc.n, ref.n);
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
                }
                EXPECT_GT(p[s], 0.0) << "the sampled strategy has zero density";
                EXPECT_TRUE(tb::strategyValid(ref, s));
                ++checked;
                if (::testing::Test::HasFailure()) return;
            }
    }
    EXPECT_GT(checked, 1000) << "too few connections exercised";
    if (specular) {
        EXPECT_GT(withDelta, 100) << "too few paths through mirrors or glass";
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

}  // namespace
