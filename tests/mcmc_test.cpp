// The Markov-chain core of pssmlt and mmlt (integrators/mcmc/primary_samples.h,
// metropolis.h): PrimarySamples' small, large and lazy steps with accept/reject,
// acceptance, the expected-value splat weights and metropolisStep, run exactly
// as MarkovChainIntegrator runs them, on integrands I(u) of one primary
// dimension (dimension 0, dims::kFilm, which without setFilmPixels is the raw
// value) with known integrals.
//
// Independence. Every chain has its own (seed, stream) and, after its start,
// its own reseeded stream, as the integrator's chains do; a chain starts from
// an exact draw of the target (rejection sampling through large steps of its
// own PrimarySamples, then accept() and reseed(), as the integrator accepts its
// resampled bootstrap path), so a correct kernel keeps every later state
// distributed exactly as I / b: there is no burn-in to discard. The
// distribution tests bin only the FINAL state of each of many chains, so their
// counts are multinomial (i.i.d. states) whatever the autocorrelation within a
// chain; the splat tests' standard errors come from the spread of the
// per-chain estimates, which are independent.
//
// Significance: chi-square tests reject at p < 1e-6 (tests/chi2.h); z-tests of
// moments at |z| > 4.89 (two-sided 1e-6); the splat tests at family-wise
// alpha 1e-3 per case over its bins and total (Bonferroni). Seed kSeed, with a
// stated stream per case.
//
// Mutation checks (made by hand in metropolis.h/.cpp and primary_samples.cpp,
// then reverted), each failing here:
//   acceptance inverted, min(1, Ix / Iy): StationaryOnOneDimension (chi2 up to
//     1e5; the zero region entered), LazyCatchUp (dimension 0), SplatsAreUnbiased
//     (z -594 on the total), AcceptanceAndWeightsByHand;
//   1.1 b in the normalisation: SplatsAreUnbiased (totals 10% high; measured
//     when b was inside the weights, Kelemen's form);
//   a small step always positive: StationaryOnOneDimension (chi2 93.7 to 3e5),
//     LazyCatchUp (mean displacement z 2927), SplatsAreUnbiased (z 279).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "core/sampling/rng.h"
#include "integrators/mcmc/metropolis.h"
#include "integrators/mcmc/primary_samples.h"
#include "tests/chi2.h"

using namespace tb;

namespace {

constexpr uint64_t kSeed = 20261225;
constexpr double kAlpha = 1e-6;      // distribution tests
constexpr double kFamily = 1e-3;     // splat tests, per case (Bonferroni over its checks)
constexpr double kTwoPiD = 6.283185307179586;

// Quantile of chi-square (dof) at upper tail p, and of |N(0,1)| at two-sided p.
double chi2Quantile(int dof, double p) {
    double lo = 0, hi = 10.0 * dof + 200;
    for (int i = 0; i < 200; ++i) {
        const double mid = 0.5 * (lo + hi);
        (tbtest::chi2Survival(mid, dof) > p ? lo : hi) = mid;
    }
    return hi;
}
double zQuantile(double twoSided) {
    double lo = 0, hi = 40;
    for (int i = 0; i < 200; ++i) {
        const double mid = 0.5 * (lo + hi);
        (std::erfc(mid / std::sqrt(2.0)) > twoSided ? lo : hi) = mid;
    }
    return hi;
}

// ------------------------------------------------------------------ targets

struct Target {
    const char* name;
    double (*I)(double);
    double (*F)(double);  // antiderivative, F(0) = 0: the integral over [0, u)
    double max;           // bound for the start's rejection sampling
    int bins;
};

double smoothI(double u) { return 1 + 0.8 * std::sin(kTwoPiD * u); }
double smoothF(double u) { return u - 0.8 / kTwoPiD * (std::cos(kTwoPiD * u) - 1); }
// Zero on [0.3, 0.6), wider than any small step: only large steps cross it.
double zeroI(double u) { return u >= 0.3 && u < 0.6 ? 0.0 : 1 + u; }
double zeroF(double u) {
    auto g = [](double t) { return t + t * t / 2; };
    if (u < 0.3) return g(u);
    if (u < 0.6) return g(0.3);
    return g(0.3) + g(u) - g(0.6);
}
// A peak of width 0.01 (below s2 = 1/64) on a floor of 0.02.
constexpr double kPeakW = 0.01, kPeakC = 0.3;
double peakI(double u) { return 0.02 + std::exp(-0.5 * (u - kPeakC) * (u - kPeakC) / (kPeakW * kPeakW)); }
double peakF(double u) {
    const double k = kPeakW * std::sqrt(kPi / 2), s = kPeakW * std::sqrt(2.0);
    return 0.02 * u + k * (std::erf((u - kPeakC) / s) - std::erf(-kPeakC / s));
}

const Target kSmooth{"1 + 0.8 sin(2 pi u)", smoothI, smoothF, 1.8, 32};
const Target kZero{"zero on [0.3, 0.6)", zeroI, zeroF, 2.0, 20};
const Target kPeak{"peak w 0.01", peakI, peakF, 1.02, 50};

int binOf(float u, int K) { return std::min(int(double(u) * K), K - 1); }
std::vector<double> binMasses(const Target& t) {
    std::vector<double> m(size_t(t.bins));
    for (int k = 0; k < t.bins; ++k) m[size_t(k)] = t.F(double(k + 1) / t.bins) - t.F(double(k) / t.bins);
    return m;
}

// The path of a 1-D target: I(u) at u = dimension 0, splatted at x = u.
auto pathOf(const Target& t) {
    return [&t](PrimarySamples& x) {
        const float u = x.get1D(dims::kFilm);
        return PathSample{float(t.I(double(u))), u, 0};
    };
}

// A chain as the integrator starts one: an exact draw from I / b (rejection
// sampling of large steps, the rejected ones undone by reject()), accept(),
// then the chain's own stream.
template <class Path>
PathSample startChain(PrimarySamples& x, const Target& t, Path&& path, uint64_t id) {
    Rng pick(kSeed, 0x5ca1ab1eull, id);
    for (;;) {
        x.startIteration(true);
        const PathSample p = path(x);
        if (double(pick.uniform()) * t.max < double(p.f)) {
            x.accept();
            x.reseed(kSeed, 0x100000000ull + id);
            return p;
        }
        x.reject();
    }
}

struct Case {
    const Target* t;
    float pLarge, s2;
    int chains, steps;
    uint64_t id;  // streams id << 24 | chain
};

// ------------------------------------------------------------------ 1. stationarity

// Final states of c.chains chains after c.steps steps each, binned.
tbtest::Chi2Result stationarity(const Case& c) {
    const Target& t = *c.t;
    const double b = t.F(1);
    std::vector<double> obs(size_t(t.bins), 0.0), expect = binMasses(t);
    for (double& e : expect) e *= double(c.chains) / b;
    auto path = pathOf(t);
    auto noSplat = [](const PathSample&, float) {};
    for (int k = 0; k < c.chains; ++k) {
        const uint64_t id = c.id << 24 | uint64_t(k);
        PrimarySamples x(kSeed, id, c.s2);
        PathSample cur = startChain(x, t, path, id);
        for (int s = 0; s < c.steps; ++s) metropolisStep(x, cur, c.pLarge, path, noSplat);
        obs[size_t(binOf(cur.x, t.bins))] += 1;
    }
    return tbtest::chi2Test(obs, expect);
}

void expectChi2(const tbtest::Chi2Result& r, const char* what) {
    const double bound = chi2Quantile(std::max(r.dof, 1), kAlpha);
    std::printf("  %s: chi2 = %.1f (dof %d), bound %.1f at p = 1e-6, p = %.3g\n", what, r.stat, r.dof, bound, r.p);
    EXPECT_TRUE(r.error.empty()) << what << ": " << r.describe();
    EXPECT_LT(r.stat, bound) << what << ": " << r.describe();
}

TEST(Metropolis, StationaryOnOneDimension) {
    const Case cases[] = {
        {&kSmooth, 0.3f, 1.0f / 64, 20000, 64, 1},  {&kSmooth, 0.0f, 1.0f / 64, 20000, 256, 2},
        {&kSmooth, 1.0f, 1.0f / 64, 20000, 16, 3},  {&kZero, 0.3f, 1.0f / 64, 20000, 64, 4},
        {&kZero, 0.0f, 1.0f / 64, 20000, 256, 5},   {&kPeak, 0.3f, 1.0f / 64, 20000, 64, 6},
        {&kPeak, 0.0f, 1.0f / 64, 20000, 256, 7},   {&kSmooth, 0.0f, 0.25f, 20000, 64, 8},
    };
    for (const Case& c : cases) {
        char what[160];
        std::snprintf(what, sizeof what, "%s, pLarge %.1f, s2 %.4g, final state of %d chains x %d steps", c.t->name,
                      c.pLarge, c.s2, c.chains, c.steps);
        expectChi2(stationarity(c), what);
    }
}

// Lazy catch-up: dimension 1 read only every k-th iteration (small steps only),
// so smallSteps takes n > 1 missed steps at once (k = 4: mostly n <= 8, the
// explicit loop; k = 32: n > 8, the normal approximation). Its final value is
// uniform (chi-square), dimension 0 still follows I, and the accepted
// displacements d between reads, n accepted iterations apart, have mean 0 and
// variance n sigma^2 with sigma^2 = s2^2 (1 - (s1/s2)^2) / (2 log(s2/s1)), the
// variance of one exponential step, for the loop and the normal alike. They
// are independent (fresh draws; acceptance depends on dimension 0 only), so
// r = d / (sigma sqrt n) are i.i.d. with mean 0 and E[r^2] = 1: z-tests.
TEST(PrimarySamples, LazyCatchUpKeepsTheMarginals) {
    const float s2 = 1.0f / 64;
    const double s1 = s2 / 16.0, L = std::log(double(s2) / s1);
    const double sigma = s2 * std::sqrt((1 - (s1 / s2) * (s1 / s2)) / (2 * L));
    const int kChains = 20000, kSteps = 256;
    const double zBound = zQuantile(kAlpha);
    for (int every : {4, 32}) {
        const Target& t = kSmooth;
        std::vector<double> obs0(size_t(t.bins), 0.0), exp0 = binMasses(t), obs1(32, 0.0), exp1(32, kChains / 32.0);
        for (double& e : exp0) e *= double(kChains) / t.F(1);
        double sr = 0, sr2 = 0, sr4 = 0, sr3 = 0;
        int64_t nr = 0, nLoop = 0;
        for (int k = 0; k < kChains; ++k) {
            const uint64_t id = uint64_t(100 + every) << 24 | uint64_t(k);
            PrimarySamples x(kSeed, id, s2);
            bool readNow = false, haveLast = false;
            float proposed1 = 0, last1 = 0;
            int64_t lastIter = 0;
            auto path = [&](PrimarySamples& xs) {
                const float u = xs.get1D(dims::kFilm);
                if (readNow) proposed1 = xs.get1D(1);
                return PathSample{float(t.I(double(u))), u, 0};
            };
            PathSample cur = startChain(x, t, path, id);
            auto noSplat = [](const PathSample&, float) {};
            for (int s = 1; s <= kSteps; ++s) {
                readNow = s % every == 0;
                const bool ok = metropolisStep(x, cur, 0.0f, path, noSplat).accepted;
                if (!(readNow && ok)) continue;
                if (haveLast) {
                    const int64_t n = x.iteration() - lastIter;
                    double d = double(proposed1) - double(last1);
                    d -= std::floor(d + 0.5);  // wrapped into [-0.5, 0.5)
                    const double r = d / (sigma * std::sqrt(double(n)));
                    sr += r, sr2 += r * r, sr3 += r * r * r, sr4 += r * r * r * r, ++nr, nLoop += n <= 8;
                }
                haveLast = true, last1 = proposed1, lastIter = x.iteration();
            }
            obs0[size_t(binOf(cur.x, t.bins))] += 1;
            // The final value of dimension 1: read in one more (always accepted) iteration.
            readNow = true;
            metropolisStep(x, cur, 0.0f, [&](PrimarySamples& xs) {
                xs.get1D(dims::kFilm);
                proposed1 = xs.get1D(1);
                return PathSample{1e30f, 0, 0};  // I(y) > I(x): accepted
            }, noSplat);
            obs1[size_t(binOf(proposed1, 32))] += 1;
        }
        const double m = sr / nr, m2 = sr2 / nr;
        const double zMean = m / std::sqrt((m2 - m * m) / nr);
        const double zVar = (m2 - 1) / std::sqrt((sr4 / nr - m2 * m2) / nr);
        char what[160];
        std::snprintf(what, sizeof what, "dimension 1 read every %d-th iteration, its final value", every);
        expectChi2(tbtest::chi2Test(obs1, exp1), what);
        std::snprintf(what, sizeof what, "dimension 0 beside it (every %d)", every);
        expectChi2(tbtest::chi2Test(obs0, exp0), what);
        std::printf("  every %d: %lld displacements (%.0f%% with n <= 8): mean r z = %.2f, E[r^2] = %.4f z = %.2f, bound %.2f\n",
                    every, (long long)nr, 100.0 * nLoop / nr, zMean, m2, zVar, zBound);
        EXPECT_LT(std::fabs(zMean), zBound) << "every " << every;
        EXPECT_LT(std::fabs(zVar), zBound) << "every " << every;
        if (every == 4) {
            EXPECT_GT(nLoop, nr / 2);  // the loop is exercised
        } else {
            EXPECT_LT(nLoop, nr / 10);  // the normal is exercised
        }
    }
}

// ------------------------------------------------------------------ 2. splatting

// Splats sum weight f into bins of x = u; a chain's estimate of the integral
// over bin k is its sum / its iterations (the integrators' normalisation with b
// the exact integral). Per-chain estimates are independent: z-tests with
// their standard error, Bonferroni over bins and the total.
TEST(Metropolis, SplatsAreUnbiased) {
    // Small steps alone move a chain slowly (s2 = 1/64): its per-bin estimates
    // spread more, so that case runs more chains to keep the bins' error under 2%.
    const int kSteps = 256;
    for (const Target* tp : {&kSmooth, &kZero}) {
        const Target& t = *tp;
        const double b = t.F(1);
        const std::vector<double> exact = binMasses(t);
        const int K = t.bins;
        for (float pLarge : {0.0f, 0.3f, 1.0f}) {
            const int kChains = pLarge == 0 ? 24000 : 4000;
            const uint64_t caseId = 200 + uint64_t(pLarge * 10) + (tp == &kZero ? 50 : 0);
            std::vector<double> s(size_t(K + 1), 0.0), s2(size_t(K + 1), 0.0), est(size_t(K + 1));
            auto path = pathOf(t);
            for (int c = 0; c < kChains; ++c) {
                const uint64_t id = caseId << 24 | uint64_t(c);
                PrimarySamples x(kSeed, id, 1.0f / 64);
                PathSample cur = startChain(x, t, path, id);
                std::fill(est.begin(), est.end(), 0.0);
                auto splat = [&](const PathSample& p, float w) { est[size_t(binOf(p.x, K))] += double(w) * p.f; };
                for (int i = 0; i < kSteps; ++i) metropolisStep(x, cur, pLarge, path, splat);
                double total = 0;
                for (int k = 0; k < K; ++k) total += est[size_t(k)];
                est[size_t(K)] = total;
                for (int k = 0; k <= K; ++k) {
                    const double e = b * est[size_t(k)] / kSteps;  // b outside the splats, as the integrators have it
                    s[size_t(k)] += e, s2[size_t(k)] += e * e;
                }
            }
            const double zBound = zQuantile(kFamily / (K + 1));
            double worst = 0;
            int worstBin = -1;
            std::vector<double> relSe;
            for (int k = 0; k <= K; ++k) {
                const double want = k < K ? exact[size_t(k)] : b;
                const double mean = s[size_t(k)] / kChains;
                if (want == 0) {  // a bin of zero density gets nothing, exactly
                    EXPECT_EQ(mean, 0.0) << t.name << " pLarge " << pLarge << " bin " << k;
                    continue;
                }
                // With pLarge = 0 and f = I the total is b every iteration (b f / I):
                // its spread is float rounding, so the error floor is 1e-6 of the value.
                const double se = std::max(std::sqrt(std::max(0.0, s2[size_t(k)] / kChains - mean * mean) / (kChains - 1)),
                                           1e-6 * want);
                const double z = (mean - want) / se;
                if (k < K) relSe.push_back(se / want);
                if (std::fabs(z) > std::fabs(worst)) worst = z, worstBin = k;
                EXPECT_LT(std::fabs(z), zBound) << t.name << " pLarge " << pLarge << (k < K ? " bin " : " total ") << k
                                                << ": " << mean << " vs " << want << " +- " << se;
            }
            std::nth_element(relSe.begin(), relSe.begin() + relSe.size() / 2, relSe.end());
            const double medRel = relSe[relSe.size() / 2];
            std::printf("  %s, pLarge %.1f: total %.5f (exact %.5f), worst z = %.2f (%s %d), bound %.2f; median bin rel. se %.4f\n",
                        t.name, pLarge, s[size_t(K)] / kChains, b, worst, worstBin == K ? "total" : "bin", worstBin, zBound,
                        medRel);
            EXPECT_LT(medRel, 0.02) << "too noisy to see a bias";
        }
    }
}

// ------------------------------------------------------------------ 3. reject restores

// Every proposal reads the base dimensions (camera, light-subpath and mmlt's
// choice slots); some also read a dimension for the first time. After reject()
// the base dimensions read again return bit for bit their values in the
// accepted state, for small and large steps. A dimension first read during a
// rejected proposal is undone too: a copy of the chain taken before that
// proposal, reseeded alike, then gives the same bits on every later proposal,
// and after the next accepted large step on every dimension.
TEST(PrimarySamples, RejectRestoresEveryDimension) {
    const std::vector<int> base = {dims::kFilm, dims::kLens, dims::camera(0, dims::kDirection), dims::camera(3, dims::kRoulette),
                                   dims::kLightEmitPoint, dims::light(2, dims::kLobe), PrimarySamples::kChoiceDim};
    PrimarySamples x(kSeed, 300, 1.0f / 64);
    Rng drive(kSeed, 301, 0);
    std::vector<float> state(base.size() * 2);
    auto readBase = [&](std::vector<float>& out) {
        for (size_t i = 0; i < base.size(); ++i) {
            const Vec2 v = x.get2D(base[i]);
            out[2 * i] = v.x, out[2 * i + 1] = v.y;
        }
    };
    x.startIteration(true);
    readBase(state);
    x.accept();
    int nextNew = 10, rejectedSmall = 0, rejectedLarge = 0, newInRejected = 0, copies = 0;
    for (int it = 0; it < 400; ++it) {
        const bool large = drive.uniform() < 0.3f, accept = drive.uniform() < 0.5f, fresh = drive.uniform() < 0.3f;
        PrimarySamples before = x;
        x.startIteration(large);
        std::vector<float> proposal(state.size());
        readBase(proposal);
        int newDim = -1;
        if (fresh) newDim = nextNew++, x.get2D(newDim), x.get2D(dims::kLightSubpath + newDim);
        if (accept) {
            x.accept();
            state = proposal;
            continue;
        }
        x.reject();
        // Read again outside a proposal: exactly the accepted state (no steps taken).
        std::vector<float> again(state.size());
        readBase(again);
        for (size_t i = 0; i < state.size(); ++i)
            ASSERT_EQ(again[i], state[i]) << "iteration " << it << (large ? " large" : " small") << ", value " << i;
        EXPECT_NE(proposal, state) << "the rejected proposal moved nothing";
        (large ? rejectedLarge : rejectedSmall) += 1;
        if (newDim < 0) continue;
        ++newInRejected;
        // The copy taken before the proposal and the chain after reject(): same
        // bits from here on once both draw from one stream.
        if (copies++ >= 20) continue;
        PrimarySamples a = x, c = before;
        a.reseed(kSeed, 400 + uint64_t(it)), c.reseed(kSeed, 400 + uint64_t(it));
        std::vector<int> all = base;
        all.push_back(newDim), all.push_back(dims::kLightSubpath + newDim);
        for (int step = 0; step < 6; ++step) {
            const bool lg = step == 3;  // small, small, small, large, small, small
            a.startIteration(lg), c.startIteration(lg);
            const auto& dimsNow = step > 3 ? all : base;
            for (int d : dimsNow) {
                const Vec2 va = a.get2D(d), vc = c.get2D(d);
                ASSERT_EQ(va.x, vc.x) << "iteration " << it << " step " << step << " dim " << d;
                ASSERT_EQ(va.y, vc.y) << "iteration " << it << " step " << step << " dim " << d;
            }
            a.accept(), c.accept();
        }
    }
    std::printf("  %d rejected small steps, %d rejected large steps restored bit for bit; %d with a first-read dimension\n",
                rejectedSmall, rejectedLarge, newInRejected);
    EXPECT_GT(rejectedSmall, 50);
    EXPECT_GT(rejectedLarge, 20);
    EXPECT_GT(newInRejected, 20);
}

// A dimension first read in a rejected small step right after an accepted
// large step: the state keeps the value it had before that step, not the
// proposal's. The next small step moves it from there by one step of length
// in [s1, s2], so it differs from the rejected value by at most 2 s2 and is
// not the rejected value (had reject() kept it, n = 0 steps would return it).
TEST(PrimarySamples, RejectUndoesAFirstReadDimension) {
    const float s2 = 1.0f / 64;
    int checked = 0;
    for (int trial = 0; trial < 200; ++trial) {
        PrimarySamples x(kSeed, 500 + uint64_t(trial), s2);
        x.startIteration(true);
        x.get2D(0);
        x.accept();
        x.startIteration(false);
        x.get2D(0);
        const Vec2 rejected = x.get2D(7);
        x.reject();
        x.startIteration(false);
        const Vec2 next = x.get2D(7);
        for (float dv : {next.x - rejected.x, next.y - rejected.y}) {
            double d = double(dv);
            d -= std::floor(d + 0.5);
            EXPECT_NE(d, 0.0) << "trial " << trial << ": the rejected value was kept";
            EXPECT_LE(std::fabs(d), 2 * double(s2) * (1 + 1e-5)) << "trial " << trial;
        }
        ++checked;
    }
    std::printf("  %d first-read dimensions restored after a rejected small step\n", checked);
}

// ------------------------------------------------------------------ 4. reproducibility

TEST(PrimarySamples, SameSeedSameChainReseedDiffers) {
    auto run = [](PrimarySamples& x, int steps, bool reseedAfterStart, uint64_t reseedStream) {
        std::vector<float> seq;
        auto path = [&](PrimarySamples& xs) {
            const float u = xs.get1D(dims::kFilm);
            const Vec2 v = xs.get2D(dims::camera(1, dims::kDirection));
            seq.push_back(u), seq.push_back(v.x), seq.push_back(v.y);
            return PathSample{float(smoothI(double(u))), u, 0};
        };
        x.startIteration(true);
        PathSample cur = path(x);
        x.accept();
        if (reseedAfterStart) x.reseed(kSeed, reseedStream);
        auto noSplat = [](const PathSample&, float) {};
        for (int i = 0; i < steps; ++i) metropolisStep(x, cur, 0.3f, path, noSplat);
        return seq;
    };
    PrimarySamples a(kSeed, 600, 1.0f / 64), b(kSeed, 600, 1.0f / 64), c(kSeed, 601, 1.0f / 64);
    PrimarySamples d(kSeed, 600, 1.0f / 64), e(kSeed, 600, 1.0f / 64), f(kSeed, 600, 1.0f / 64);
    const auto sa = run(a, 1000, false, 0), sb = run(b, 1000, false, 0), sc = run(c, 1000, false, 0);
    const auto sd = run(d, 1000, true, 7), se = run(e, 1000, true, 7), sf = run(f, 1000, true, 8);
    EXPECT_EQ(sa, sb) << "same (seed, stream), different sequences";
    EXPECT_EQ(sd, se) << "same reseed, different sequences";
    // The start (one large step) is the same; from the reseed on they differ.
    ASSERT_EQ(sa.size(), sd.size());
    EXPECT_TRUE(std::equal(sa.begin(), sa.begin() + 3, sd.begin()));
    EXPECT_TRUE(std::equal(sd.begin(), sd.begin() + 3, sf.begin()));
    size_t diffC = 0, diffD = 0, diffF = 0;
    for (size_t i = 3; i < sa.size(); ++i) diffC += sa[i] != sc[i], diffD += sa[i] != sd[i], diffF += sd[i] != sf[i];
    std::printf("  %zu values: same seed identical; another stream differs in %zu, a reseed in %zu, another reseed in %zu\n",
                sa.size(), diffC, diffD, diffF);
    EXPECT_GT(diffC, sa.size() * 9 / 10);
    EXPECT_GT(diffD, sa.size() * 9 / 10);
    EXPECT_GT(diffF, sa.size() * 9 / 10);
}

// acceptance and splatWeights at hand-worked values.
TEST(Metropolis, AcceptanceAndWeightsByHand) {
    EXPECT_EQ(acceptance(2.0f, 1.0f), 0.5f);
    EXPECT_EQ(acceptance(1.0f, 2.0f), 1.0f);
    EXPECT_EQ(acceptance(0.0f, 0.5f), 1.0f);
    EXPECT_EQ(acceptance(1.0f, 0.0f), 0.0f);
    // Ix = 2, Iy = 1, a = 0.5: current (1 - a) / Ix = 0.25, proposal a / Iy = 0.5.
    SplatWeights w = splatWeights(2, 1, 0.5f);
    EXPECT_FLOAT_EQ(w.current, 0.25f);
    EXPECT_FLOAT_EQ(w.proposal, 0.5f);
    w = splatWeights(0, 1, 1.0f);  // a path of no contribution gets no splat
    EXPECT_EQ(w.current, 0.0f);
    EXPECT_FLOAT_EQ(w.proposal, 1.0f);
}

}  // namespace
