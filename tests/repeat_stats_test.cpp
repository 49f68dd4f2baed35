// The squared bias over repeats (experiments/repeat_stats.h) on synthetic
// images with a known truth: its estimate is unbiased, its 95% jackknife
// interval covers the truth at least at its nominal rate, and it excludes 0
// where the bias is large.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "experiments/repeat_stats.h"

namespace tb {
namespace {

struct Trial {
    double truth;
    Bias2 b;
};

// P pixels of truth t_p ~ U(0, 1), a per-pixel bias ~ N(0, biasSd), noise
// N(0, 0.25 (t_p + 0.1)) per repeat, a reference with noise N(0, 0.05^2).
Trial trial(std::mt19937_64& rng, int R, double biasSd) {
    const int P = 2000;
    std::uniform_real_distribution<double> u(0, 1);
    std::normal_distribution<double> n(0, 1);
    std::vector<std::vector<float>> x(R, std::vector<float>(P));
    std::vector<float> ref(P);
    double truth = 0;
    for (int p = 0; p < P; ++p) {
        const double t = u(rng), b = biasSd * n(rng), sd = 0.5 * std::sqrt(t + 0.1);
        truth += b * b;
        for (int r = 0; r < R; ++r) x[r][p] = float(t + b + sd * n(rng));
        ref[p] = float(t + 0.05 * n(rng));
    }
    std::vector<const std::vector<float>*> xs;
    for (const auto& im : x) xs.push_back(&im);
    return {truth / P, bias2OverRepeats(xs, ref, 0.05 * 0.05)};
}

TEST(RepeatStats, StudentQuantiles) {
    EXPECT_NEAR(studentT975(1), 12.706, 1e-3);
    EXPECT_NEAR(studentT975(3), 3.182, 1e-3);
    EXPECT_NEAR(studentT975(1000), 1.96, 1e-9);
}

// 300 trials per case (seed 7): the coverage's standard deviation at 0.95 is
// sqrt(0.95 0.05 / 300) = 0.0126, so coverage >= 0.95 - 4 x 0.0126 = 0.90 is
// the 4-sigma bound (the jackknife of this U-statistic is conservative: about
// 0.97-0.99 in a numpy run of the same model). The mean estimate over trials
// lies within 4 standard errors of the mean truth.
TEST(RepeatStats, JackknifeIntervalCoversTheTruth) {
    std::mt19937_64 rng(7);
    for (int R : {3, 4, 8})
        for (double sd : {0.0, 0.05, 0.2}) {
            const int N = 300;
            int covered = 0;
            double sumErr = 0, sumErr2 = 0;
            for (int k = 0; k < N; ++k) {
                const Trial t = trial(rng, R, sd);
                covered += t.b.lo <= t.truth && t.truth <= t.b.hi;
                const double e = t.b.value - t.truth;
                sumErr += e, sumErr2 += e * e;
            }
            const double cov = double(covered) / N, meanErr = sumErr / N, se = std::sqrt((sumErr2 / N - meanErr * meanErr) / N);
            EXPECT_GE(cov, 0.95 - 4 * 0.0126) << "R " << R << " bias sd " << sd;
            EXPECT_LT(std::abs(meanErr), 4 * se + 1e-12) << "R " << R << " bias sd " << sd << " (unbiased)";
        }
}

// Where bias^2 (0.04) is several times the noise of its estimate, the interval
// excludes 0 in nearly every trial; with no bias it holds 0 in most.
TEST(RepeatStats, IntervalSeparatesBiasFromNoise) {
    std::mt19937_64 rng(11);
    int excluded = 0, held = 0;
    for (int k = 0; k < 100; ++k) excluded += !trial(rng, 4, 0.2).b.zeroInside();
    for (int k = 0; k < 100; ++k) held += trial(rng, 4, 0.0).b.zeroInside();
    EXPECT_GE(excluded, 95);
    EXPECT_GE(held, 90);
}

TEST(RepeatStats, FewRepeats) {
    std::vector<float> a{1, 2}, ref{1, 2};
    EXPECT_TRUE(std::isnan(bias2OverRepeats({&a}, ref, 0).value));
    const Bias2 two = bias2OverRepeats({&a, &a}, ref, 0);
    EXPECT_EQ(two.value, 0.0);
    EXPECT_TRUE(std::isnan(two.lo));
}

}  // namespace
}  // namespace tb
