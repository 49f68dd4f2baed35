// Every sampling routine against its density, by Pearson's chi-square test
// (the method of Mitsuba's chi2.py, after Jakob's "sample/pdf consistency"):
// bin N samples in a 2-D parameterisation of the domain, integrate the claimed
// density over each bin numerically for the expected counts, pool bins with an
// expected count below 5, and reject if the p-value is below 1e-6.
//
// Significance: each chi-square test rejects a correct sampler with probability
// 1e-6; with the 23 chi-square tests (6 of them Henyey-Greenstein) and 4 binomial checks (5 sigma, two-sided
// 5.7e-7) of this file, the chance of any false alarm is below 27 x 1e-6
// (Bonferroni). Deterministic checks use float-rounding tolerances. Every test uses a fixed seed (kSeed = 20240611, stream = a per-test
// constant), so the outcome is reproducible; the p-values are printed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numeric>
#include <string>
#include <vector>

#include "core/scene/bsdf.h"
#include "core/scene/camera.h"
#include "core/input/parser.h"
#include "core/sampling/rng.h"
#include "core/sampling/sampling.h"
#include "core/scene/phase.h"
#include "core/scene/scene.h"
#include "tests/chi2.h"

using namespace tb;

namespace {

// The seed; TB_SAMPLING_SEED overrides it, to see that the p-values of a
// correct sampler spread uniformly over seeds (the tests are run with the default).
const uint64_t kSeed = [] {
    const char* e = std::getenv("TB_SAMPLING_SEED");
    return e ? std::strtoull(e, nullptr, 10) : uint64_t(20240611);
}();
constexpr int kN = 1000000;
constexpr double kAlpha = 1e-6;  // per-test significance
constexpr double kTwoPi = 6.283185307179586;

// ------------------------------------------------------------------ statistics

// Pearson's chi-square test with pooling of small cells: tests/chi2.h.
using tbtest::Chi2Result;
using tbtest::chi2Survival;
using tbtest::gammaQ;
using tbtest::chi2Test;

// Also the normalisation: the expected counts (the density's integral times N)
// must sum to N within 1e-3, a deficit Pearson's statistic alone would only
// see at 1e6 samples if it exceeded about 3 %. The quadrature error is far
// smaller (exact or adaptive rules below).
#define EXPECT_CHI2_PASSES(r)                                              \
    do {                                                                   \
        const Chi2Result r_ = (r);                                         \
        std::printf("    %s\n", r_.describe().c_str());                    \
        EXPECT_TRUE(r_.error.empty()) << r_.describe();                    \
        EXPECT_GE(r_.p, kAlpha) << r_.describe();                          \
        EXPECT_NEAR(r_.expected, r_.observed, 1e-3 * r_.observed) << r_.describe(); \
    } while (0)

// A regular nx x ny grid of cells over [x0, x1] x [y0, y1].
struct Grid {
    int nx, ny;
    double x0, x1, y0, y1;
    int size() const { return nx * ny; }
    double dx() const { return (x1 - x0) / nx; }
    double dy() const { return (y1 - y0) / ny; }
    // Cell of (x, y), or -1 outside the grid (NaN included).
    int cell(double x, double y) const {
        if (!(x >= x0 && x <= x1 && y >= y0 && y <= y1)) return -1;
        const int i = std::min(int((x - x0) / dx()), nx - 1), j = std::min(int((y - y0) / dy()), ny - 1);
        return j * nx + i;
    }
    // Integral of the density f(x, y) over each cell: midpoint rule on a
    // sub x sub grid (exact for densities affine in each variable).
    std::vector<double> integrate(const std::function<double(double, double)>& f, int sub) const {
        std::vector<double> m(size());
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) m[j * nx + i] = integrateCell(f, i, j, sub);
        return m;
    }
    // For densities with edges (a luminaire's outline seen from a point, the
    // image border): f also reports which region (x, y) is in. A cell is
    // integrated on the coarse sub-grid when all its coarse points and those of
    // its 8 neighbours (y wraps around if wrapY, for phi) see one region;
    // otherwise (edges, and slivers the coarse points miss) on the fine one.
    std::vector<double> integrateAdaptive(const std::function<double(double, double, int*)>& f, int coarse, int fine,
                                          bool wrapY, int* refinedCells) const {
        std::vector<double> m(size());
        std::vector<int> region(size());
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                int first = INT32_MIN, r = 0;
                bool mixed = false;
                m[j * nx + i] = integrateCell(
                    [&](double x, double y) {
                        const double v = f(x, y, &r);
                        if (first == INT32_MIN) first = r;
                        mixed |= r != first;
                        return v;
                    },
                    i, j, coarse);
                region[j * nx + i] = mixed ? INT32_MIN : first;
            }
        *refinedCells = 0;
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const int own = region[j * nx + i];
                bool refine = own == INT32_MIN;
                for (int dj = -1; dj <= 1 && !refine; ++dj)
                    for (int di = -1; di <= 1 && !refine; ++di) {
                        const int ii = i + di;
                        int jj = j + dj;
                        if (wrapY) jj = (jj + ny) % ny;
                        if (ii < 0 || ii >= nx || jj < 0 || jj >= ny) continue;
                        refine |= region[jj * nx + ii] != own;
                    }
                if (!refine) continue;
                int r;
                m[j * nx + i] = integrateCell([&](double x, double y) { return f(x, y, &r); }, i, j, fine);
                ++*refinedCells;
            }
        return m;
    }
    double integrateCell(const std::function<double(double, double)>& f, int i, int j, int sub) const {
        const double hx = dx() / sub, hy = dy() / sub;
        double s = 0;
        for (int b = 0; b < sub; ++b)
            for (int a = 0; a < sub; ++a) s += f(x0 + i * dx() + (a + 0.5) * hx, y0 + j * dy() + (b + 0.5) * hy);
        return s * hx * hy;
    }
};

std::vector<double> scaled(std::vector<double> v, double s) {
    for (double& x : v) x *= s;
    return v;
}

// Directions as (cos theta, phi) about an axis: d omega = d(cos theta) d phi.
struct SphericalCoords {
    Frame frame;
    explicit SphericalCoords(Vec3 axis) : frame(normalize(axis)) {}
    Vec3 dir(double c, double phi) const {
        const double s = std::sqrt(std::max(0.0, 1 - c * c));
        return normalize(frame.toWorld(Vec3(float(s * std::cos(phi)), float(s * std::sin(phi)), float(c))));
    }
    void coords(Vec3 w, double* c, double* phi) const {
        const Vec3 l = frame.toLocal(w);
        *c = std::clamp(double(l.z), -1.0, 1.0);
        double p = std::atan2(double(l.y), double(l.x));
        if (p < 0) p += kTwoPi;
        *phi = std::min(p, std::nextafter(kTwoPi, 0.0));
    }
};

// Chi-square of directions against a solid-angle density on the full sphere.
// Samples outside the grid (NaN directions) are counted in *outside if given,
// else they fail the test.
template <class SampleFn, class PdfFn>
Chi2Result directionChi2(uint64_t stream, Vec3 axis, SampleFn sample, PdfFn pdfW, int nc = 32, int nphi = 64,
                         int sub = 16, int* outsideCount = nullptr) {
    const SphericalCoords sc(axis);
    const Grid g{nc, nphi, -1, 1, 0, kTwoPi};
    std::vector<double> obs(g.size());
    Rng rng(kSeed, stream, 0);
    int outside = 0;
    for (int k = 0; k < kN; ++k) {
        const Vec3 w = sample(rng);
        double c, phi;
        sc.coords(w, &c, &phi);
        const int cell = g.cell(c, phi);
        if (cell < 0) ++outside;
        else obs[cell] += 1;
    }
    if (outsideCount) *outsideCount = outside;
    else EXPECT_EQ(outside, 0);
    auto expected = scaled(g.integrate([&](double c, double phi) { return pdfW(sc.dir(c, phi)); }, sub), kN);
    if (outside > 0) {  // compare the counts of the samples that were made
        obs.push_back(outside);
        expected.push_back(outside);
    }
    return chi2Test(obs, expected);
}

Vec2 uniform2(Rng& rng) {
    const float a = rng.uniform();
    return {a, rng.uniform()};
}

}  // namespace

// ------------------------------------------------------------------ the machinery itself

TEST(Chi2Machinery, IncompleteGammaKnownValues) {
    // Q(1, x) = exp(-x); Q(1/2, x) = erfc(sqrt x); chi-square critical values
    // (Abramowitz & Stegun table 26.8): dof 10 at 5 %: 18.307; dof 1 at 1e-6: 23.928.
    for (double x : {0.01, 0.5, 1.0, 2.0, 7.5, 40.0}) {
        EXPECT_NEAR(gammaQ(1, x), std::exp(-x), 1e-12 * std::max(1.0, std::exp(-x)) + 1e-15) << x;
        EXPECT_NEAR(gammaQ(0.5, x), std::erfc(std::sqrt(x)), 1e-10) << x;
    }
    EXPECT_NEAR(chi2Survival(18.307, 10), 0.05, 1e-5);
    EXPECT_NEAR(chi2Survival(23.928, 1), 1e-6, 1e-9);
    // Large dof, as in the tests below: the median of chi-square(k) is about
    // k (1 - 2/(9k))^3 (Wilson-Hilferty), so Q there is 1/2.
    for (int k : {500, 2000, 8000}) {
        const double med = k * std::pow(1 - 2.0 / (9 * k), 3);
        EXPECT_NEAR(chi2Survival(med, k), 0.5, 2e-3) << k;
        EXPECT_LT(chi2Survival(k + 7 * std::sqrt(2.0 * k), k), 1e-6) << k;  // 7 sigma above the mean
    }
}

TEST(Chi2Machinery, RejectsAWrongDensity) {
    // Cosine-weighted samples tested against the uniform-hemisphere density:
    // the test must fail, else it could not detect anything.
    const auto r = directionChi2(
        1, {0, 0, 1}, [](Rng& rng) { return sampleCosineHemisphere(uniform2(rng)); },
        [](Vec3 w) { return w.z > 0 ? 0.5 * kInvPi : 0.0; });
    std::printf("    (wrong density) %s\n", r.describe().c_str());
    EXPECT_LT(r.p, 1e-12);
    // A density 5 % too low everywhere fails the chi-square (the counts are not
    // renormalised); 1 % too low passes it but fails the normalisation check.
    const auto r2 = directionChi2(
        2, {0, 0, 1}, [](Rng& rng) { return sampleCosineHemisphere(uniform2(rng)); },
        [](Vec3 w) { return 0.95 * pdfCosineHemisphere(w.z); });
    std::printf("    (5%% low) %s\n", r2.describe().c_str());
    EXPECT_LT(r2.p, 1e-6);
    const auto r4 = directionChi2(
        2, {0, 0, 1}, [](Rng& rng) { return sampleCosineHemisphere(uniform2(rng)); },
        [](Vec3 w) { return 0.99 * pdfCosineHemisphere(w.z); });
    EXPECT_GT(std::fabs(r4.expected - r4.observed), 1e-3 * r4.observed);
    // Samples in a zero-density cell fail outright.
    const auto r3 = chi2Test({1, 10, 10}, {0, 10, 11});
    EXPECT_FALSE(r3.error.empty());
    EXPECT_EQ(r3.p, 0);
}

// ------------------------------------------------------------------ Rng

TEST(Rng, DeterministicAndDistinct) {
    auto seq = [](uint64_t s, uint64_t st, uint64_t i) {
        Rng r(s, st, i);
        std::vector<uint32_t> v(64);
        for (auto& x : v) x = uint32_t(r.next64() >> 32);
        return v;
    };
    EXPECT_EQ(seq(1, 2, 3), seq(1, 2, 3));
    EXPECT_NE(seq(1, 2, 3), seq(1, 2, 4));
    EXPECT_NE(seq(1, 2, 3), seq(1, 3, 3));
    EXPECT_NE(seq(1, 2, 3), seq(2, 2, 3));
    EXPECT_NE(seq(0, 0, 0), seq(0, 0, 1));
    // Swapping coordinates gives a different generator (the hash is not symmetric).
    EXPECT_NE(seq(1, 2, 3), seq(1, 3, 2));
    EXPECT_NE(seq(1, 2, 3), seq(2, 1, 3));
    // First outputs of neighbouring indices all differ (no collisions among 1e5).
    std::vector<uint64_t> firsts;
    for (uint64_t i = 0; i < 100000; ++i) {
        Rng r(kSeed, 7, i);
        firsts.push_back(r.next64());
    }
    std::sort(firsts.begin(), firsts.end());
    EXPECT_EQ(std::adjacent_find(firsts.begin(), firsts.end()), firsts.end());
}

TEST(Rng, UniformInUnitInterval) {
    // 1e6 draws: all in [0, 1), multiples of 2^-24; 1024 equal bins by chi-square.
    Rng rng(kSeed, 3, 0);
    std::vector<double> obs(1024);
    float lo = 1, hi = 0;
    bool onGrid = true;
    for (int k = 0; k < kN; ++k) {
        const float u = rng.uniform();
        lo = std::min(lo, u), hi = std::max(hi, u);
        onGrid &= std::ldexp(u, 24) == std::floor(std::ldexp(u, 24));
        obs[std::min(int(u * 1024), 1023)] += 1;
    }
    EXPECT_GE(lo, 0.0f);
    EXPECT_LT(hi, 1.0f);
    EXPECT_TRUE(onGrid);
    EXPECT_CHI2_PASSES(chi2Test(obs, std::vector<double>(1024, kN / 1024.0)));
    // Pairs of successive draws: uniform on the unit square (64 x 64 cells).
    Rng rng2(kSeed, 4, 0);
    std::vector<double> obs2(64 * 64);
    for (int k = 0; k < kN; ++k) {
        const float a = rng2.uniform(), b = rng2.uniform();
        obs2[std::min(int(a * 64), 63) * 64 + std::min(int(b * 64), 63)] += 1;
    }
    EXPECT_CHI2_PASSES(chi2Test(obs2, std::vector<double>(64 * 64, kN / 4096.0)));
}

// ------------------------------------------------------------------ directions

TEST(Sampling, CosineHemisphere) {
    // Full-sphere bins about +z: the lower hemisphere must stay empty.
    Rng check(kSeed, 10, 0);
    for (int k = 0; k < 10000; ++k) {
        const Vec3 w = sampleCosineHemisphere(uniform2(check));
        ASSERT_NEAR(length(w), 1, 1e-5);
        ASSERT_GE(w.z, 0);
    }
    EXPECT_CHI2_PASSES(directionChi2(
        11, {0, 0, 1}, [](Rng& rng) { return sampleCosineHemisphere(uniform2(rng)); },
        [](Vec3 w) { return double(pdfCosineHemisphere(w.z)); }));
    // The corner cases of the map stay on the hemisphere.
    for (Vec2 u : {Vec2{0, 0}, Vec2{0.5f, 0.5f}, Vec2{0, 1}, Vec2{0x1.fffffep-1f, 0x1.fffffep-1f}, Vec2{0.5f, 0}}) {
        const Vec3 w = sampleCosineHemisphere(u);
        EXPECT_TRUE(isFinite(w));
        EXPECT_NEAR(length(w), 1, 1e-5);
    }
    // The inline map (polar disk, sin/cos from a 4096-interval table with
    // linear interpolation, error bound 2.9e-7) against the same map in
    // double with std::cos/sin, on a 1024^2 grid of u (cell corners, u = 0
    // included): x, y and z^2 within 1e-6 (table error plus float rounding;
    // z itself is ill-conditioned at the rim).
    double worst = 0;
    for (int j = 0; j <= 1024; ++j)
        for (int i = 0; i <= 1024; ++i) {
            const Vec2 u{std::min(i / 1024.0f, 0x1.fffffep-1f), std::min(j / 1024.0f, 0x1.fffffep-1f)};
            const double r = std::sqrt(double(u.x)), phi = 2 * M_PI * double(u.y);
            const double x = r * std::cos(phi), y = r * std::sin(phi), z2 = 1 - double(u.x);
            const Vec3 w = sampleCosineHemisphere(u);
            worst = std::max({worst, std::fabs(w.x - x), std::fabs(w.y - y), std::fabs(double(w.z) * w.z - z2)});
        }
    // Random u too, away from the grid's table nodes.
    for (int k = 0; k < 100000; ++k) {
        const Vec2 u = uniform2(check);
        const double r = std::sqrt(double(u.x)), phi = 2 * M_PI * double(u.y);
        const Vec3 w = sampleCosineHemisphere(u);
        worst = std::max({worst, std::fabs(w.x - r * std::cos(phi)), std::fabs(w.y - r * std::sin(phi))});
    }
    EXPECT_LT(worst, 1e-6);
    EXPECT_EQ(pdfCosineHemisphere(-0.5f), 0.0f);
    EXPECT_FLOAT_EQ(pdfCosineHemisphere(1), kInvPi);
}

TEST(Sampling, UniformSphere) {
    // Binned about a tilted axis, so the test does not share the sampler's z axis.
    EXPECT_CHI2_PASSES(directionChi2(
        12, {0.3f, -0.5f, 0.8f}, [](Rng& rng) { return sampleUniformSphere(uniform2(rng)); },
        [](Vec3) { return double(pdfUniformSphere()); }));
}

// Henyey-Greenstein (core/scene/phase.h): samplePhase binned in (cos theta, phi)
// about the propagation axis -wo, 64 x 16 cells, against expected counts from
// the exact CDF of cos theta, P(cos <= x) = (1 - g^2) / (2 g) (1 / sqrt(1 + g^2
// - 2 g x) - 1 / (1 + g)), and a uniform phi (midpoint quadrature cannot
// resolve the peak at g = 0.95). One chi-square test per g (stream 40 + i),
// from strong back- to strong forward scattering. Also: pdfW == phaseEval for
// every sample, and 2 pi times the integral of p over cos theta is 1 (fine
// midpoint rule, 2e6 steps) for the same g.
TEST(Phase, HenyeyGreensteinSampling) {
    const Vec3 wo = normalize(Vec3{0.3f, -0.5f, 0.8f});
    const float gs[] = {-0.9f, -0.3f, 0.0f, 0.5f, 0.9f, 0.95f};
    const int nc = 64, nphi = 16;
    const SphericalCoords sc(-wo);
    for (int i = 0; i < 6; ++i) {
        const double g = gs[i];
        SCOPED_TRACE("g = " + std::to_string(g));
        auto cdf = [&](double x) {
            if (g == 0) return 0.5 * (x + 1);
            return (1 - g * g) / (2 * g) * (1 / std::sqrt(1 + g * g - 2 * g * x) - 1 / (1 + g));
        };
        std::vector<double> obs(nc * nphi, 0.0), expected(nc * nphi, 0.0);
        for (int a = 0; a < nc; ++a)
            for (int b = 0; b < nphi; ++b)
                expected[a * nphi + b] = kN * (cdf(-1 + 2.0 * (a + 1) / nc) - cdf(-1 + 2.0 * a / nc)) / nphi;
        Rng rng(kSeed, 40 + i, 0);
        float worst = 0;
        for (int k = 0; k < kN; ++k) {
            const PhaseSample s = samplePhase(gs[i], wo, uniform2(rng));
            worst = std::max(worst, std::fabs(s.pdfW - phaseEval(gs[i], wo, s.wi)) / s.pdfW);
            double c, phi;
            sc.coords(s.wi, &c, &phi);
            const int a = std::min(int((c + 1) / 2 * nc), nc - 1), b = std::min(int(phi / kTwoPi * nphi), nphi - 1);
            obs[a * nphi + b] += 1;
        }
        EXPECT_CHI2_PASSES(chi2Test(obs, expected));
        EXPECT_LT(worst, 1e-3f);
        double integral = 0;
        const int steps = 2000000;
        for (int k = 0; k < steps; ++k) integral += henyeyGreenstein(float(-1 + (k + 0.5) * 2.0 / steps), gs[i]) * (2.0 / steps);
        EXPECT_NEAR(2 * kPi * integral, 1.0, 1e-3);
    }
}

// Lambertian sampling (two-sided diffuse): bsdfSample and sampleDiffuse from wo
// on either side of a tilted ng, against bsdfPdf over the full sphere.
TEST(Sampling, LambertianBsdf) {
    const Vec3 ng = normalize(Vec3{0.3f, -0.5f, 0.8f});
    const Frame f(ng);
    const float R = 0.6f;
    Material diffuse;
    diffuse.type = MaterialType::Diffuse, diffuse.R = R;
    Material lum;
    lum.type = MaterialType::Luminaire, lum.R = R, lum.Le = 3;
    struct Case {
        const char* what;
        Vec3 wo;
        const Material* m;
        bool direct;  // sampleDiffuse instead of bsdfSample
    };
    const Vec3 woFront = f.toWorld(normalize(Vec3{0.5f, 0.2f, 0.7f}));
    const Vec3 woBack = f.toWorld(normalize(Vec3{-0.1f, 0.6f, -0.4f}));
    const Case cases[] = {{"front, bsdfSample", woFront, &diffuse, false}, {"back, bsdfSample", woBack, &diffuse, false},
                          {"front, sampleDiffuse", woFront, &diffuse, true}, {"back, luminaire", woBack, &lum, false}};
    for (int ci = 0; ci < 4; ++ci) {
        const Case& c = cases[ci];
        SCOPED_TRACE(c.what);
        std::printf("  %s\n", c.what);
        const Material& m = *c.m;
        int bad = 0, none = 0;
        auto sample = [&](Rng& rng) -> Vec3 {
            const float uLobe = rng.uniform();
            const Vec2 u = uniform2(rng);
            const auto s = c.direct ? sampleDiffuse(m.R, ng, c.wo, u) : bsdfSample(m, ng, c.wo, uLobe, u, TransportMode::Radiance);
            if (!s) return ++none, Vec3{NAN, NAN, NAN};  // counted outside the grid
            const bool ok = dot(ng, s->wi) * dot(ng, c.wo) > 0 && s->weight == R && !s->delta &&
                            std::fabs(length(s->wi) - 1) < 1e-5f &&
                            std::fabs(s->pdfW - bsdfPdf(m, ng, c.wo, s->wi)) < 1e-6f &&
                            std::fabs(s->pdfRevW - bsdfPdf(m, ng, s->wi, c.wo)) < 1e-6f &&
                            std::fabs(bsdfEval(m, ng, c.wo, s->wi, TransportMode::Radiance) * std::fabs(dot(ng, s->wi)) -
                                      s->weight * s->pdfW) < 1e-6f;
            bad += !ok;
            return s->wi;
        };
        // u.x or u.y exactly 0 (probability 2 x 2^-24) maps to the disk's rim,
        // z = 0, where sampleDiffuse returns no sample: Poisson with mean 0.12
        // at 1e6, so at most 4 (P(X >= 5) = 2e-7); they land outside the grid.
        int outside = 0;
        EXPECT_CHI2_PASSES(directionChi2(20 + ci, ng, sample, [&](Vec3 wi) { return double(bsdfPdf(m, ng, c.wo, wi)); },
                                         32, 64, 16, &outside));
        EXPECT_EQ(bad, 0);
        EXPECT_LE(none, 4);
        EXPECT_EQ(outside, none);
    }
    // wo in the tangent plane has no hemisphere: no sample.
    EXPECT_FALSE(sampleDiffuse(R, {0, 0, 1}, {1, 0, 0}, {0.3f, 0.3f}).has_value());
    EXPECT_FALSE(bsdfSample(diffuse, {0, 1, 0}, {0, 0, -1}, 0.5f, {0.3f, 0.3f}, TransportMode::Radiance).has_value());
}

// ------------------------------------------------------------------ luminaires

namespace {

// Four luminaires of similar power and different shape, a non-emissive `l`
// quad, and a floor. From kRef (0, 0.5, 0) every luminaire's front face is in
// view and no two overlap in direction.
//  A: 1 m square at y = 2.8 facing down, Le 2      (power 2 pi)
//  B: 0.5 m square at y = 2.5 facing down, Le 8    (power 2 pi)
//  C: convex, non-rectangular, tilted quad facing kRef, area 0.4032, Le 5
//  D: sphere r = 0.3 at (1.2, 1, -1.2), Le 2        (power 0.72 pi^2)
//  E: `l 0.5 0` quad on the floor: a luminaire by material that emits nothing.
const Vec3 kRef{0, 0.5f, 0};

struct LightScene {
    std::string text;
    Vec3 cVerts[4];
};

LightScene lightSceneText() {
    LightScene s;
    const Vec3 o{-1.5f, 1.5f, -0.5f};
    const Frame fr(normalize(kRef - o));
    const float p2[4][2] = {{0, 0}, {1, 0}, {0.8f, 0.6f}, {0.1f, 0.9f}};  // convex, CCW, area 0.63
    char buf[512];
    std::string c = "q";
    for (int i = 0; i < 4; ++i) {
        s.cVerts[i] = o + fr.s * (0.8f * (p2[i][0] - 0.5f)) + fr.t * (0.8f * (p2[i][1] - 0.45f));
        std::snprintf(buf, sizeof buf, "  %.9g %.9g %.9g", s.cVerts[i].x, s.cVerts[i].y, s.cVerts[i].z);
        c += buf;
    }
    c += "  l 0.5 5\n";
    s.text = "# light-sampling test scene\n"
             "q -3 0 -3  -3 0 3  3 0 3  3 0 -3  d 0.5\n"
             "q -0.5 2.8 -0.5  0.5 2.8 -0.5  0.5 2.8 0.5  -0.5 2.8 0.5  l 0.7 2\n"
             "q 1.25 2.5 0.25  1.75 2.5 0.25  1.75 2.5 0.75  1.25 2.5 0.75  l 0.5 8\n" +
             c +
             "q 1.8 0.01 1.8  1.8 0.01 2.2  2.2 0.01 2.2  2.2 0.01 1.8  l 0.5 0\n"
             "s 1.2 1 -1.2 0.3  l 0.5 2\n";
    return s;
}

// Plane coordinates of a quad and the inverse of its bilinear map
// P(u, v) = a + e u + f v + g u v (a..d = v0..v3), by Newton's method in double.
struct QuadParam {
    double a[2], e[2], f[2], g[2];
    Vec3 origin, s, t;
    explicit QuadParam(const Primitive& q) : origin(q.v[0]) {
        const Frame fr(q.n);
        s = fr.s, t = fr.t;
        double p[4][2];
        for (int i = 0; i < 4; ++i) to2d(q.v[i], p[i]);
        for (int k = 0; k < 2; ++k) {
            a[k] = p[0][k];
            e[k] = p[1][k] - p[0][k];
            f[k] = p[3][k] - p[0][k];
            g[k] = p[0][k] - p[1][k] + p[2][k] - p[3][k];
        }
    }
    void to2d(Vec3 x, double* out) const {
        const Vec3 d = x - origin;
        out[0] = double(d.x) * s.x + double(d.y) * s.y + double(d.z) * s.z;
        out[1] = double(d.x) * t.x + double(d.y) * t.y + double(d.z) * t.z;
    }
    // |dP/du x dP/dv|: area per unit (u, v); affine in u and v.
    double jacobian(double u, double v) const {
        const double pu[2] = {e[0] + g[0] * v, e[1] + g[1] * v}, pv[2] = {f[0] + g[0] * u, f[1] + g[1] * u};
        return std::fabs(pu[0] * pv[1] - pu[1] * pv[0]);
    }
    bool invert(Vec3 x, double* u, double* v) const {
        double p[2];
        to2d(x, p);
        double uu = 0.5, vv = 0.5;
        for (int it = 0; it < 50; ++it) {
            const double r0 = a[0] + e[0] * uu + f[0] * vv + g[0] * uu * vv - p[0];
            const double r1 = a[1] + e[1] * uu + f[1] * vv + g[1] * uu * vv - p[1];
            const double j00 = e[0] + g[0] * vv, j01 = f[0] + g[0] * uu, j10 = e[1] + g[1] * vv, j11 = f[1] + g[1] * uu;
            const double det = j00 * j11 - j01 * j10;
            uu -= (r0 * j11 - r1 * j01) / det;
            vv -= (j00 * r1 - j10 * r0) / det;
        }
        *u = uu, *v = vv;
        return std::isfinite(uu) && std::isfinite(vv);
    }
    double area() const {
        const Grid g1{1, 1, 0, 1, 0, 1};
        return g1.integrateCell([&](double u, double v) { return jacobian(u, v); }, 0, 0, 2);
    }
};

}  // namespace

TEST(LightSampling, PickProbabilityIsProportionalToPower) {
    const LightScene ls = lightSceneText();
    const Scene scene(parseSceneText(ls.text, "lights.geom"));
    ASSERT_EQ(scene.lightCount(), 4);  // E emits nothing: not a light
    double total = 0;
    std::vector<double> power(scene.primitiveCount());
    for (int i = 0; i < scene.primitiveCount(); ++i) {
        const Primitive& p = scene.primitive(i);
        const double area = p.kind == Primitive::Kind::Sphere ? 4 * M_PI * double(p.radius) * p.radius : QuadParam(p).area();
        EXPECT_NEAR(p.area, area, 1e-5 * area) << i;
        power[i] = p.material.isEmissive() ? p.material.Le * M_PI * area : 0;
        total += power[i];
    }
    EXPECT_NEAR(QuadParam(scene.primitive(3)).area(), 0.63 * 0.64, 1e-6);
    EXPECT_NEAR(scene.totalLightPower(), total, 1e-5 * total);
    for (int i = 0; i < scene.primitiveCount(); ++i) {
        EXPECT_NEAR(scene.lightPickPmf(i), power[i] / total, 1e-6) << i;
        EXPECT_NEAR(scene.lightPdfA(i), power[i] / total / scene.primitive(i).area, 1e-5) << i;
    }
    EXPECT_EQ(scene.lightPdfA(0), 0.0f);  // the floor
    EXPECT_EQ(scene.lightPdfA(4), 0.0f);  // `l 0.5 0`
    EXPECT_EQ(scene.lightPickPmf(4), 0.0f);
}

// Area-domain chi-square: each light's points binned in its own parameterisation
// (quads: bilinear (u, v), 16 x 16; sphere: (y, phi), 16 x 32), expected count
// N * pick * (mass of the cell under the uniform area density). One test over
// all cells of all lights, so the pick probabilities are tested too; and the
// pick frequencies alone as a 4-cell chi-square.
TEST(LightSampling, AreaDensityAndPicks) {
    const LightScene ls = lightSceneText();
    const Scene scene(parseSceneText(ls.text, "lights.geom"));
    std::vector<int> lights;
    for (int i = 0; i < scene.primitiveCount(); ++i)
        if (scene.lightPickPmf(i) > 0) lights.push_back(i);
    ASSERT_EQ(lights.size(), 4u);
    // Pick frequencies against power Le pi A from the geometry (not lightPickPmf).
    std::vector<double> pickObs(lights.size()), pickExp(lights.size());
    double totalPower = 0;
    for (size_t k = 0; k < lights.size(); ++k) {
        const Primitive& p = scene.primitive(lights[k]);
        pickExp[k] = p.material.Le * (p.kind == Primitive::Kind::Sphere ? 4 * M_PI * p.radius * p.radius : QuadParam(p).area());
        totalPower += pickExp[k];
    }
    for (double& e : pickExp) e *= kN / totalPower;
    // Both quad samplers are exercised: A and B are parallelograms (linear map),
    // C is not (two triangles).
    EXPECT_TRUE(scene.primitive(1).parallelogram);
    EXPECT_TRUE(scene.primitive(2).parallelogram);
    EXPECT_FALSE(scene.primitive(3).parallelogram);
    const Grid quadGrid{16, 16, 0, 1, 0, 1}, sphereGrid{16, 32, -1, 1, 0, kTwoPi};
    std::vector<std::vector<double>> obs, expect;
    std::vector<QuadParam> params;
    for (const int& prim : lights) {
        const Primitive& p = scene.primitive(prim);
        const double pick = pickExp[&prim - lights.data()] / kN;
        if (p.kind == Primitive::Kind::Quad) {
            const QuadParam qp(p);
            const double area = qp.area();
            expect.push_back(scaled(quadGrid.integrate([&](double u, double v) { return qp.jacobian(u, v) / area; }, 4), kN * pick));
            obs.emplace_back(quadGrid.size());
        } else {
            expect.push_back(std::vector<double>(sphereGrid.size(), kN * pick / sphereGrid.size()));
            obs.emplace_back(sphereGrid.size());
        }
    }
    Rng rng(kSeed, 30, 0);
    int outside = 0, wrong = 0;
    for (int n = 0; n < kN; ++n) {
        const float uLight = rng.uniform();
        const LightPoint lp = scene.sampleLightPoint(uLight, uniform2(rng));
        const size_t k = std::find(lights.begin(), lights.end(), lp.prim) - lights.begin();
        if (k == lights.size()) {
            ++wrong;
            continue;
        }
        pickObs[k] += 1;
        const Primitive& p = scene.primitive(lp.prim);
        bool ok = lp.pdfA == scene.lightPdfA(lp.prim) && lp.Le == p.material.Le &&
                  std::fabs(lp.pdfA - scene.lightPickPmf(lp.prim) / p.area) <= 1e-6f * lp.pdfA;
        int cell;
        if (p.kind == Primitive::Kind::Quad) {
            double u, v;
            const bool inv = QuadParam(p).invert(lp.p, &u, &v);
            ok &= inv && std::fabs(dot(lp.p - p.v[0], p.n)) < 1e-5f && lp.ng.x == p.n.x && lp.ng.y == p.n.y &&
                  lp.ng.z == p.n.z;
            cell = quadGrid.cell(std::clamp(u, 0.0, 1.0), std::clamp(v, 0.0, 1.0));
            ok &= u > -1e-5 && u < 1 + 1e-5 && v > -1e-5 && v < 1 + 1e-5;
        } else {
            const Vec3 d = (lp.p - p.v[0]) / p.radius;
            ok &= std::fabs(length(d) - 1) < 1e-5f && length(lp.ng - d) < 1e-5f;
            double phi = std::atan2(double(d.z), double(d.x));
            if (phi < 0) phi += kTwoPi;
            cell = sphereGrid.cell(std::clamp(double(d.y), -1.0, 1.0), std::min(phi, std::nextafter(kTwoPi, 0.0)));
        }
        wrong += !ok;
        if (cell < 0) ++outside;
        else obs[k][cell] += 1;
    }
    EXPECT_EQ(wrong, 0);
    EXPECT_EQ(outside, 0);
    std::vector<double> allObs, allExp;
    for (size_t k = 0; k < lights.size(); ++k) {
        allObs.insert(allObs.end(), obs[k].begin(), obs[k].end());
        allExp.insert(allExp.end(), expect[k].begin(), expect[k].end());
    }
    EXPECT_CHI2_PASSES(chi2Test(pickObs, pickExp));
    EXPECT_CHI2_PASSES(chi2Test(allObs, allExp));
    // The non-rectangular quad alone, so its triangle split is tested on its own.
    const size_t kc = std::find(lights.begin(), lights.end(), 3) - lights.begin();
    ASSERT_LT(kc, lights.size());
    EXPECT_CHI2_PASSES(chi2Test(obs[kc], scaled(expect[kc], pickObs[kc] / pickExp[kc])));
}

// Solid-angle checks of light sampling at kRef: the directions toward sampled
// points whose front face looks at kRef, against pdfW = pdfA dist^2 / |cos_l|,
// integrated over each cell by casting its sub-grid directions into the scene
// (intersect gives t and the face). This is the conversion the path tracer
// uses. The quads (A, B, C) and the sphere (D) are tested apart, each with
// the samples of the other lights (or faces) as one more cell.
namespace {

// pdfW toward w from kRef, and which luminaire (or -1) it sees.
double lightPdfW(const Scene& scene, Vec3 w, int* what) {
    *what = -1;
    const auto h = scene.intersect(Ray{kRef, w, INFINITY});
    if (!h || scene.lightPdfA(h->prim) == 0) return 0.0;
    const double cosL = dot(h->ng, w);
    if (cosL >= 0) return 0.0;  // back face: emits nothing, not sampled toward here
    *what = h->prim;
    return double(scene.lightPdfA(h->prim)) * double(h->t) * h->t / -cosL;
}

}  // namespace

// Quads: (cos theta, phi) about +y, 32 x 64 cells, 8 x 8 sub-grid; 96 x 96 in
// and next to the cells a luminaire's outline crosses.
TEST(LightSampling, SolidAngleDensityQuads) {
    const LightScene ls = lightSceneText();
    const Scene scene(parseSceneText(ls.text, "lights.geom"));
    const SphericalCoords sc({0, 1, 0});
    const Grid g{32, 64, -1, 1, 0, kTwoPi};
    const int sphere = scene.primitiveCount() - 1;
    ASSERT_EQ(scene.primitive(sphere).kind, Primitive::Kind::Sphere);
    int refined = 0;
    std::vector<double> expected = g.integrateAdaptive(
        [&](double c, double phi, int* what) {
            const double p = lightPdfW(scene, sc.dir(c, phi), what);
            return *what == sphere ? 0.0 : p;
        },
        8, 96, true, &refined);
    // The integral of pdfW over the quads' directions is their pick probability.
    const double total = std::accumulate(expected.begin(), expected.end(), 0.0);
    std::printf("    %d of %d cells refined; integral of pdfW = %.6f, expected %.6f\n", refined, g.size(), total,
                1 - scene.lightPickPmf(sphere));
    EXPECT_NEAR(total, 1 - scene.lightPickPmf(sphere), 1e-3);
    expected = scaled(expected, kN);
    expected.push_back(kN * scene.lightPickPmf(sphere));  // the sphere's samples
    std::vector<double> obs(g.size() + 1);
    Rng rng(kSeed, 31, 0);
    int hidden = 0;
    for (int n = 0; n < kN; ++n) {
        const float uLight = rng.uniform();
        const LightPoint lp = scene.sampleLightPoint(uLight, uniform2(rng));
        if (lp.prim == sphere) {
            obs[g.size()] += 1;
            continue;
        }
        const Vec3 w = normalize(lp.p - kRef);
        // The scene is built so that every quad faces kRef and nothing hides it.
        const auto h = scene.intersect(Ray{kRef, w, INFINITY});
        // (A ray toward a point within float rounding of an edge may miss.)
        double u, v;
        QuadParam(scene.primitive(lp.prim)).invert(lp.p, &u, &v);
        const bool nearEdge = std::min({u, 1 - u, v, 1 - v}) < 1e-4;
        hidden += dot(lp.ng, w) >= 0 || ((!h || h->prim != lp.prim) && !nearEdge);
        double c, phi;
        sc.coords(w, &c, &phi);
        obs[g.cell(c, phi)] += 1;
    }
    EXPECT_EQ(hidden, 0);
    EXPECT_CHI2_PASSES(chi2Test(obs, expected));
}

// Sphere D (radius r, centre at distance d): directions in (u, phi) about the
// direction to the centre, u = sqrt(cos alpha - cos alpha_max), with alpha_max
// the silhouette's angle, sin alpha_max = r / d. In these coordinates
// d omega = 2u du dphi, and 2u cancels the 1/|cos_l| of pdfW, which grows as
// 1/u toward the silhouette: the integrand is smooth and the silhouette is a
// cell edge, so 8 x 8 midpoint sub-grids suffice. 16 x 32 cells, plus one cell
// for the far side's samples, expected N pick (1 + r / d) / 2, and one for the
// other lights'.
TEST(LightSampling, SolidAngleDensitySphere) {
    const LightScene ls = lightSceneText();
    const Scene scene(parseSceneText(ls.text, "lights.geom"));
    const int sphere = scene.primitiveCount() - 1;
    const Primitive& D = scene.primitive(sphere);
    ASSERT_EQ(D.kind, Primitive::Kind::Sphere);
    const Vec3 toC = D.v[0] - kRef;
    const double d = length(toC), r = D.radius;
    const double cosMax = std::sqrt(1 - r * r / (d * d)), uMax = std::sqrt(1 - cosMax);
    const SphericalCoords sc(toC);
    const Grid g{16, 32, 0, uMax, 0, kTwoPi};
    const auto dir = [&](double u, double phi) { return sc.dir(cosMax + u * u, phi); };
    int misses = 0;  // sub-grid rays that do not see the sphere's front
    std::vector<double> expected = g.integrate(
        [&](double u, double phi) {
            int what;
            const double p = lightPdfW(scene, dir(u, phi), &what);
            misses += what != sphere;
            return p * 2 * u;
        },
        8);
    EXPECT_EQ(misses, 0);
    const double pick = scene.lightPickPmf(sphere), total = std::accumulate(expected.begin(), expected.end(), 0.0);
    std::printf("    integral of pdfW over the sphere = %.6f, expected pick (1 - r/d)/2 = %.6f\n", total,
                pick * (1 - r / d) / 2);
    EXPECT_NEAR(total, pick * (1 - r / d) / 2, 1e-4);
    expected = scaled(expected, kN);
    expected.push_back(kN * pick * (1 + r / d) / 2);  // far side
    expected.push_back(kN * (1 - pick));              // the quads
    std::vector<double> obs(expected.size());
    Rng rng(kSeed, 32, 0);
    for (int n = 0; n < kN; ++n) {
        const float uLight = rng.uniform();
        const LightPoint lp = scene.sampleLightPoint(uLight, uniform2(rng));
        const Vec3 w = normalize(lp.p - kRef);
        if (lp.prim != sphere) {
            obs[g.size() + 1] += 1;
        } else if (dot(lp.ng, w) >= 0) {
            obs[g.size()] += 1;
        } else {
            double c, phi;
            sc.coords(w, &c, &phi);
            obs[g.cell(std::sqrt(std::clamp(c - cosMax, 0.0, uMax * uMax)), phi)] += 1;
        }
    }
    EXPECT_CHI2_PASSES(chi2Test(obs, expected));
}

// ------------------------------------------------------------------ dielectric

namespace {

// Textbook Fresnel (Hecht, Optics, eq. 4.42-4.43 in sin/tan form), in double.
double fresnelHecht(double thetaI, double etaI, double etaT) {
    const double sinT = etaI / etaT * std::sin(thetaI);
    if (sinT >= 1) return 1;
    const double thetaT = std::asin(sinT);
    if (thetaI == 0) return std::pow((etaT - etaI) / (etaT + etaI), 2);
    const double rs = std::sin(thetaI - thetaT) / std::sin(thetaI + thetaT);
    const double rp = std::tan(thetaI - thetaT) / std::tan(thetaI + thetaT);
    return 0.5 * (rs * rs + rp * rp);
}

}  // namespace

TEST(Dielectric, FresnelValues) {
    for (float eta : {1.33f, 1.5f, 2.4f, 1 / 1.5f}) {
        const float f0 = (eta - 1) * (eta - 1) / ((eta + 1) * (eta + 1));
        EXPECT_NEAR(fresnelDielectric(1, eta), f0, 1e-7f) << eta;
        EXPECT_NEAR(fresnelDielectric(-1, eta), f0, 1e-7f) << eta;  // same from inside
    }
    EXPECT_NEAR(fresnelDielectric(1, 1.5f), 0.04f, 1e-7f);
    const double eta = 1.5;
    for (int k = 0; k <= 89; ++k) {
        const double thetaI = k * M_PI / 180;
        const float cosI = float(std::cos(thetaI));
        // Against the textbook form, from outside ...
        EXPECT_NEAR(fresnelDielectric(cosI, float(eta)), fresnelHecht(thetaI, 1, eta), 2e-6) << k;
        // ... and from inside (cos < 0 means wo is on the inner side).
        EXPECT_NEAR(fresnelDielectric(-cosI, float(eta)), fresnelHecht(thetaI, eta, 1), 2e-6) << k;
        // Reciprocity: the refracted pair has equal reflectance, F(cos_i) = F(-cos_t).
        const double sinT = std::sin(thetaI) / eta;
        const float cosT = float(std::sqrt(1 - sinT * sinT));
        // (Float rounding of cos_t grows toward grazing incidence: 2e-6 up to
        // 80 deg, 5e-5 beyond.)
        EXPECT_NEAR(fresnelDielectric(cosI, float(eta)), fresnelDielectric(-cosT, float(eta)), k <= 80 ? 2e-6 : 5e-5) << k;
    }
    // Beyond the critical angle asin(1/1.5) = 41.8 deg from inside: TIR.
    EXPECT_EQ(fresnelDielectric(-float(std::cos(45 * M_PI / 180)), 1.5f), 1.0f);
    EXPECT_LT(fresnelDielectric(-float(std::cos(41 * M_PI / 180)), 1.5f), 1.0f);
    EXPECT_NEAR(fresnelDielectric(0.0f, 1.5f), 1.0f, 1e-6f);  // grazing
}

TEST(Dielectric, SampleFrequenciesSnellAndWeights) {
    const Vec3 ng = normalize(Vec3{0.2f, 1, -0.3f});
    const Frame fr(ng);
    Material glass;
    glass.type = MaterialType::Dielectric, glass.eta = 1.5f;
    struct Case {
        const char* what;
        double thetaDeg;
        bool inside;
    };
    for (const Case& c : {Case{"outside 50 deg", 50, false}, Case{"outside 80 deg", 80, false}, Case{"inside 30 deg", 30, true},
                          Case{"outside normal", 0, false}}) {
        SCOPED_TRACE(c.what);
        const double th = c.thetaDeg * M_PI / 180;
        const Vec3 wo = fr.toWorld(Vec3(float(std::sin(th)), 0, float(c.inside ? -std::cos(th) : std::cos(th))));
        const float cosO = dot(ng, wo);
        const float F = fresnelDielectric(cosO, glass.eta);
        const double etaI = c.inside ? 1.5 : 1.0, etaT = c.inside ? 1.0 : 1.5;
        const Vec3 mirror = reflect(wo, ng);
        Rng rng(kSeed, 40, uint64_t(c.thetaDeg));
        int reflections = 0, bad = 0;
        double worstSnell = 0;
        for (int n = 0; n < kN; ++n) {
            const float uLobe = rng.uniform();
            const Vec2 u = uniform2(rng);
            const auto s = bsdfSample(glass, ng, wo, uLobe, u, TransportMode::Radiance);
            const auto si = bsdfSample(glass, ng, wo, uLobe, u, TransportMode::Importance);
            if (!s || !si) {
                ++bad;
                continue;
            }
            bool ok = s->delta && si->delta && s->pdfW == s->pdfRevW && std::fabs(length(s->wi) - 1) < 1e-5f &&
                      s->wi.x == si->wi.x && s->wi.y == si->wi.y && s->wi.z == si->wi.z && s->pdfW == si->pdfW &&
                      bsdfPdf(glass, ng, wo, s->wi) == 0 && bsdfEval(glass, ng, wo, s->wi, TransportMode::Radiance) == 0;
            if (dot(ng, s->wi) * cosO > 0) {  // reflection: the mirror direction
                ++reflections;
                ok &= length(s->wi - mirror) < 1e-6f && s->weight == 1 && si->weight == 1 && s->pdfW == F;
            } else {  // refraction: Snell, coplanar, weights 1/eta_rel^2 (radiance) and 1
                const double sinI = length(cross(wo, ng)), sinT = length(cross(s->wi, ng));
                worstSnell = std::max(worstSnell, std::fabs(etaI * sinI - etaT * sinT));
                const float etaRel = float(etaT / etaI);
                ok &= std::fabs(dot(cross(ng, wo), s->wi)) < 1e-5f && std::fabs(s->weight - 1 / (etaRel * etaRel)) < 1e-6f &&
                      si->weight == 1 && std::fabs(s->pdfW - (1 - F)) < 1e-7f &&
                      // the reverse refraction (from wi) has the same lobe probability
                      std::fabs(fresnelDielectric(dot(ng, s->wi), glass.eta) - F) < 1e-5f;
                // the refracted direction is not the mirror one reflected through the plane
                ok &= dot(s->wi, wo) < 0 || c.thetaDeg == 0;
            }
            bad += !ok;
        }
        EXPECT_EQ(bad, 0);
        EXPECT_LT(worstSnell, 1e-5);
        // Reflection count ~ Binomial(N, F): 5 sigma.
        const double sigma = std::sqrt(kN * F * (1.0 - F));
        std::printf("  %s: F = %.5f, reflected %d (expected %.0f +- %.0f)\n", c.what, F, reflections, kN * F, sigma);
        EXPECT_NEAR(reflections, kN * double(F), 5 * sigma);
    }
}

TEST(Dielectric, TotalInternalReflection) {
    const Vec3 ng = normalize(Vec3{0.2f, 1, -0.3f});
    const Frame fr(ng);
    Material glass;
    glass.type = MaterialType::Dielectric, glass.eta = 1.5f;
    for (double deg : {42.0, 60.0, 89.0}) {  // critical angle 41.81 deg
        const double th = deg * M_PI / 180;
        const Vec3 wo = fr.toWorld(Vec3(float(std::sin(th)), 0, float(-std::cos(th))));
        Rng rng(kSeed, 41, uint64_t(deg));
        int notReflected = 0;
        for (int n = 0; n < 100000; ++n) {
            const float uLobe = n == 0 ? 0x1.fffffep-1f : rng.uniform();
            const auto s = bsdfSample(glass, ng, wo, uLobe, uniform2(rng), TransportMode::Radiance);
            notReflected += !s || length(s->wi - reflect(wo, ng)) > 1e-6f || s->pdfW != 1 || s->weight != 1;
        }
        EXPECT_EQ(notReflected, 0) << deg;
    }
}

TEST(Mirror, ReflectsWithWeightR) {
    const Vec3 ng = normalize(Vec3{-0.4f, 0.1f, 0.9f});
    Material m;
    m.type = MaterialType::Mirror, m.R = 0.8f;
    for (Vec3 wo : {normalize(Vec3{0.3f, 0.2f, 0.9f}), normalize(Vec3{0.3f, 0.2f, -0.9f})}) {
        const auto s = bsdfSample(m, ng, wo, 0.5f, {0.5f, 0.5f}, TransportMode::Radiance);
        ASSERT_TRUE(s);
        EXPECT_TRUE(s->delta);
        EXPECT_EQ(s->weight, 0.8f);
        EXPECT_NEAR(dot(s->wi, ng), dot(wo, ng), 1e-6f);
        EXPECT_LT(length(cross(s->wi + wo, ng)), 1e-6f);  // wi + wo along ng
    }
}

// ------------------------------------------------------------------ Distribution1D, triangles

TEST(Distribution1D, ChiSquareAndRemappedU) {
    // 24 weights from a fixed stream, with zeros at both ends and inside; the
    // joint (index, uRemapped) histogram, 32 cells of uRemapped per index,
    // against pmf / 32: the index is right and uRemapped is uniform given it.
    Rng wr(kSeed, 50, 0);
    std::vector<double> w(24);
    for (auto& x : w) x = wr.uniform() < 0.3f ? 0.0 : std::pow(double(wr.uniform()), 3) * 10;
    w.front() = w[7] = w[8] = w.back() = 0;
    w[3] = 1e-4;  // a tiny but non-zero item
    const double total = std::accumulate(w.begin(), w.end(), 0.0);
    const Distribution1D d(w);
    ASSERT_EQ(d.size(), 24);
    EXPECT_NEAR(d.total(), total, 1e-12 * total);
    for (int i = 0; i < 24; ++i) EXPECT_NEAR(d.pmf(i), w[i] / total, 1e-7) << i;
    const int nu = 32;
    std::vector<double> obs(24 * nu), expect(24 * nu);
    for (int i = 0; i < 24; ++i)
        for (int k = 0; k < nu; ++k) expect[i * nu + k] = kN * w[i] / total / nu;
    Rng rng(kSeed, 51, 0);
    int bad = 0;
    for (int n = 0; n < kN; ++n) {
        float pmf = -1, ur = -1;
        const int i = d.sample(rng.uniform(), &pmf, &ur);
        if (i < 0 || i >= 24 || !(ur >= 0 && ur < 1) || pmf != d.pmf(i)) {
            ++bad;
            continue;
        }
        obs[i * nu + std::min(int(ur * nu), nu - 1)] += 1;
    }
    EXPECT_EQ(bad, 0);
    EXPECT_CHI2_PASSES(chi2Test(obs, expect));  // a zero-weight index fails here outright
}

TEST(Distribution1D, EdgesNeverReturnZeroWeight) {
    const std::vector<double> w = {0, 0, 1, 2, 0, 1, 0, 0};
    const Distribution1D d(w);
    EXPECT_EQ(d.sample(0.0f), 2);
    EXPECT_EQ(d.sample(0x1.fffffep-1f), 5);
    EXPECT_EQ(d.sample(1.0f), 5);  // u = 1 is outside [0, 1) but must not pick a zero-weight item
    for (float u = 0; u < 1; u += 1.0f / 4096) {
        const int i = d.sample(u);
        EXPECT_GT(w[i], 0) << u;
    }
    // Weights whose float cdf stops short of 1 before trailing zeros.
    const std::vector<double> w3 = {1, 1, 1, 0, 0};
    const Distribution1D d3(w3);
    float ur = -1;
    EXPECT_EQ(d3.sample(0x1.fffffep-1f, nullptr, &ur), 2);
    EXPECT_LT(ur, 1.0f);
    // All zero: uniform (documented fallback), single item: always 0.
    const std::vector<double> z = {0, 0, 0, 0};
    const Distribution1D dz(z);
    for (int i = 0; i < 4; ++i) EXPECT_FLOAT_EQ(dz.pmf(i), 0.25f);
    const std::vector<double> one = {3};
    const Distribution1D d1(one);
    float p1 = 0;
    EXPECT_EQ(d1.sample(0.7f, &p1, &ur), 0);
    EXPECT_EQ(p1, 1.0f);
    EXPECT_FLOAT_EQ(ur, 0.7f);
}

namespace {

// Area of the cell [x0, x1] x [y0, y1] below the line x + y = 1 (clipped polygon, shoelace).
double cellAreaBelowDiagonal(double x0, double x1, double y0, double y1) {
    const double px[4] = {x0, x1, x1, x0}, py[4] = {y0, y0, y1, y1};
    std::vector<std::pair<double, double>> out;
    for (int i = 0; i < 4; ++i) {
        const int j = (i + 1) % 4;
        const double si = 1 - px[i] - py[i], sj = 1 - px[j] - py[j];  // >= 0 inside
        if (si >= 0) out.push_back({px[i], py[i]});
        if ((si >= 0) != (sj >= 0)) {
            const double t = si / (si - sj);
            out.push_back({px[i] + t * (px[j] - px[i]), py[i] + t * (py[j] - py[i])});
        }
    }
    double a = 0;
    for (size_t i = 0; i < out.size(); ++i) {
        const auto& p = out[i];
        const auto& q = out[(i + 1) % out.size()];
        a += p.first * q.second - q.first * p.second;
    }
    return 0.5 * std::fabs(a);
}

}  // namespace

TEST(Sampling, TriangleIsUniform) {
    // Barycentric coordinates (b1, b2) of p = a + b1 (b - a) + b2 (c - a), in a
    // 32 x 32 grid over the unit square; the uniform density is 2 on b1 + b2 <= 1.
    const Vec3 a{0.3f, -1, 2}, b{2.5f, 0.2f, 1.5f}, c{-0.4f, 1.1f, 0.7f};
    const Vec3 e1 = b - a, e2 = c - a;
    const Grid g{32, 32, 0, 1, 0, 1};
    std::vector<double> expect(g.size());
    for (int j = 0; j < 32; ++j)
        for (int i = 0; i < 32; ++i)
            expect[j * 32 + i] = kN * 2 * cellAreaBelowDiagonal(i / 32.0, (i + 1) / 32.0, j / 32.0, (j + 1) / 32.0);
    EXPECT_NEAR(std::accumulate(expect.begin(), expect.end(), 0.0), kN, 1e-6 * kN);
    // Least-squares barycentrics in double (Gram matrix).
    const double g11 = dot(e1, e1), g12 = dot(e1, e2), g22 = dot(e2, e2), det = g11 * g22 - g12 * g12;
    const Vec3 n = normalize(cross(e1, e2));
    std::vector<double> obs(g.size());
    Rng rng(kSeed, 60, 0);
    int bad = 0;
    for (int k = 0; k < kN; ++k) {
        const Vec3 p = sampleTriangle(a, b, c, uniform2(rng));
        const Vec3 d = p - a;
        const double r1 = dot(d, e1), r2 = dot(d, e2);
        const double b1 = (g22 * r1 - g12 * r2) / det, b2 = (g11 * r2 - g12 * r1) / det;
        bad += std::fabs(dot(d, n)) > 1e-5f || b1 < -1e-6 || b2 < -1e-6 || b1 + b2 > 1 + 1e-6;
        obs[g.cell(std::clamp(b1, 0.0, 1.0), std::clamp(b2, 0.0, 1.0))] += 1;
    }
    EXPECT_EQ(bad, 0);
    EXPECT_CHI2_PASSES(chi2Test(obs, expect));
}

// ------------------------------------------------------------------ camera

TEST(Camera, ConnectInvertsGenerateRay) {
    const Camera cam(CameraParams{}, 64, 48);
    Rng rng(kSeed, 70, 0);
    double worst = 0;
    int bad = 0;
    for (int k = 0; k < 100000; ++k) {
        const float x = 64 * rng.uniform(), y = 48 * rng.uniform();
        const Ray r = cam.generateRay(x, y);
        const auto cc = cam.connect(r.o + r.d * 3.0f);
        if (!cc) {
            // Only points within float rounding of the image border may
            // project outside it.
            bad += std::min({x, y, 64 - x, 48 - y}) > 1e-3f;
            continue;
        }
        worst = std::max({worst, double(std::fabs(cc->rasterX - x)), double(std::fabs(cc->rasterY - y))});
        bad += r.o.x != cam.position().x || std::fabs(length(r.d) - 1) > 1e-5f || std::fabs(cc->dist - 3) > 1e-5f ||
               length(cc->wi + r.d) > 1e-5f || std::fabs(cc->pdfW - cam.pdfW(r.d)) > 1e-4f * cc->pdfW ||
               cc->We != cc->pdfW;
    }
    EXPECT_EQ(bad, 0);
    EXPECT_LT(worst, 1e-3);
    // Behind the eye, and outside the image: no connection.
    EXPECT_FALSE(cam.connect(cam.position() - cam.forward()));
    // 50 deg to the right of the axis: outside the 44.6 deg half-width.
    const Vec3 right = normalize(cross(cam.forward(), Vec3{0, 1, 0}));
    EXPECT_FALSE(cam.connect(cam.position() + normalize(cam.forward() + right * 1.19f) * 3.0f));
    EXPECT_TRUE(cam.connect(cam.position() + normalize(cam.forward() + right * 0.95f) * 3.0f));
}

namespace {

// (cos theta, phi) about the optical axis down to the image corners' angle.
struct CameraDomain {
    const Camera& cam;
    SphericalCoords sc;
    double cMin;
    explicit CameraDomain(const Camera& c) : cam(c), sc(c.forward()) {
        const Ray r = c.generateRay(0, 0);
        cMin = dot(r.d, c.forward()) - 1e-3;
    }
    bool inImage(Vec3 w) const { return cam.connect(cam.position() + w * 3.0f).has_value(); }
    double pdf(Vec3 w) const { return inImage(w) ? cam.pdfW(w) : 0.0; }
};

}  // namespace

TEST(Camera, PdfIntegratesToOneOverTheImage) {
    // Midpoint rule over a 1000 x 2000 (cos theta, phi) grid of the cap holding
    // the image. Error bound: the mass of cells whose four corners disagree on
    // being in the image (the boundary's cells), plus 4 cells for the corners.
    const Camera cam(CameraParams{}, 64, 48);
    const CameraDomain dom(cam);
    const int nc = 1000, np = 2000;
    const double dc = (1 - dom.cMin) / nc, dp = kTwoPi / np;
    std::vector<char> in((nc + 1) * (np + 1));
    for (int j = 0; j <= np; ++j)
        for (int i = 0; i <= nc; ++i) in[j * (nc + 1) + i] = dom.inImage(dom.sc.dir(dom.cMin + i * dc, j * dp));
    double integral = 0, cut = 0, maxCell = 0;
    for (int j = 0; j < np; ++j)
        for (int i = 0; i < nc; ++i) {
            const Vec3 w = dom.sc.dir(dom.cMin + (i + 0.5) * dc, (j + 0.5) * dp);
            const double cellMass = cam.pdfW(w) * dc * dp;
            integral += dom.inImage(w) ? cellMass : 0;
            const int s = in[j * (nc + 1) + i] + in[j * (nc + 1) + i + 1] + in[(j + 1) * (nc + 1) + i] + in[(j + 1) * (nc + 1) + i + 1];
            if (s != 0 && s != 4) cut += cellMass;
            maxCell = std::max(maxCell, cellMass);
        }
    const double bound = cut + 4 * maxCell + 1e-5;
    std::printf("    integral = %.6f, bound = %.2g\n", integral, bound);
    EXPECT_LT(bound, 1e-2);  // the check means something
    EXPECT_NEAR(integral, 1.0, bound);
}

TEST(Camera, GeneratedDirectionsFollowPdfW) {
    // Uniform raster points -> directions, against pdfW in (cos theta, phi)
    // cells about the optical axis (32 x 64; cells the image border crosses are
    // integrated on a 96 x 96 sub-grid, the others 8 x 8).
    const Camera cam(CameraParams{}, 64, 48);
    const CameraDomain dom(cam);
    const Grid g{32, 64, dom.cMin, 1, 0, kTwoPi};
    int refined = 0;
    const auto expect = scaled(g.integrateAdaptive(
                                   [&](double c, double phi, int* inside) {
                                       const Vec3 w = dom.sc.dir(c, phi);
                                       *inside = dom.inImage(w);
                                       return *inside ? double(cam.pdfW(w)) : 0.0;
                                   },
                                   8, 96, true, &refined),
                               kN);
    std::printf("    %d of %d cells refined\n", refined, g.size());
    std::vector<double> obs(g.size());
    Rng rng(kSeed, 71, 0);
    int outside = 0;
    for (int k = 0; k < kN; ++k) {
        const float x = 64 * rng.uniform(), y = 48 * rng.uniform();
        double c, phi;
        dom.sc.coords(cam.generateRay(x, y).d, &c, &phi);
        const int cell = g.cell(c, phi);
        if (cell < 0) ++outside;
        else obs[cell] += 1;
    }
    EXPECT_EQ(outside, 0);
    EXPECT_CHI2_PASSES(chi2Test(obs, expect));
}
