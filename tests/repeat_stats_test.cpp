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

namespace tb {
namespace {

TEST(CombineBatches, OneEstimatorIsTheMeanAndItsVariance) {
    const std::vector<std::vector<std::vector<float>>> x = {{{1, 10}, {3, 10}, {5, 10}, {7, 10}}};
    std::vector<float> img, var;
    combineBatches(x, 2, 1, img, var);
    EXPECT_FLOAT_EQ(img[0], 4);
    EXPECT_FLOAT_EQ(var[0], 20.0f / 3.0f / 4.0f);  // sum (x - 4)^2 = 20, / (B - 1) / B
    EXPECT_FLOAT_EQ(img[1], 10);
    EXPECT_FLOAT_EQ(var[1], 0);
}

// Two unbiased estimators of a known truth t_p over 200 x 100 pixels (seed
// 3), 8 batches each: A Gaussian with a per-pixel spread t_p u_p, u_p between
// 0.2 and 2 varying smoothly along a row (a period of 40 pixels, as noise
// varies across an image);
// B a mean of 16 Bernoulli samples t_p / 0.1 with probability 0.1 (its
// variance estimate correlates with its value, as a path tracer's does where
// a small light is hit rarely). The cross-fitted combination is unbiased
// (|mean (c - t)| < 4 standard errors); weights from the same batches are not
// (the same statistic fails there: the test can tell); its variance estimate
// agrees with the squared error within 4 standard errors; and its squared
// error is below either estimator's alone by more than 4 standard errors
// (noisy weights from half the batches cost some of the oracle's gain).
TEST(CombineBatches, CrossFittedInverseVarianceIsUnbiasedAndPrecise) {
    const int W = 200, P = W * 100, B = 8, m = 16;
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(0, 1);
    std::normal_distribution<double> n(0, 1);
    std::bernoulli_distribution hit(0.1);
    std::vector<std::vector<std::vector<float>>> x(2, std::vector<std::vector<float>>(B, std::vector<float>(P)));
    std::vector<double> t(P);
    for (int p = 0; p < P; ++p) {
        t[p] = 0.5 + u(rng);
        const double sdA = t[p] * (0.2 + 0.9 * (1 + std::sin(2 * M_PI * (p % W) / 40.0)));
        for (int b = 0; b < B; ++b) {
            x[0][b][p] = float(t[p] + sdA * n(rng));
            int k = 0;
            for (int i = 0; i < m; ++i) k += hit(rng);
            x[1][b][p] = float(t[p] / 0.1 * k / m);
        }
    }
    std::vector<float> img, var;
    combineBatches(x, W, P / W, img, var);
    auto meanAndSe = [&](auto f) {
        double s = 0, s2 = 0;
        for (int p = 0; p < P; ++p) {
            const double v = f(p);
            s += v, s2 += v * v;
        }
        const double mean = s / P;
        return std::pair{mean, std::sqrt((s2 / P - mean * mean) / P)};
    };
    const auto [bias, biasSe] = meanAndSe([&](int p) { return img[p] - t[p]; });
    EXPECT_LT(std::abs(bias), 4 * biasSe) << "combined: bias " << bias;
    const auto [sq, sqSe] = meanAndSe([&](int p) { return (img[p] - t[p]) * (img[p] - t[p]); });
    const auto [v, vSe] = meanAndSe([&](int p) { return double(var[p]); });
    EXPECT_LT(std::abs(sq - v), 4 * std::hypot(sqSe, vSe)) << "squared error " << sq << ", variance estimate " << v;
    for (int j = 0; j < 2; ++j) {
        const std::vector<std::vector<std::vector<float>>> one = {x[j]};
        std::vector<float> ij, vj;
        combineBatches(one, W, P / W, ij, vj);
        const auto [sqj, sqjSe] = meanAndSe([&](int p) { return (ij[p] - t[p]) * (ij[p] - t[p]); });
        EXPECT_LT(sq, sqj - 4 * std::hypot(sqSe, sqjSe)) << "estimator " << j << " alone: " << sqj;
    }
    // Inverse-variance weights from all the batches, applied to the same batches.
    const auto [naive, naiveSe] = meanAndSe([&](int p) {
        double mj[2], vj[2];
        for (int j = 0; j < 2; ++j) {
            double s = 0, q = 0;
            for (int b = 0; b < B; ++b) s += x[j][b][p];
            mj[j] = s / B;
            for (int b = 0; b < B; ++b) q += (x[j][b][p] - mj[j]) * (x[j][b][p] - mj[j]);
            vj[j] = q / (B * (B - 1.0)) + 1e-30;
        }
        const double w = (1 / vj[0]) / (1 / vj[0] + 1 / vj[1]);
        return w * mj[0] + (1 - w) * mj[1] - t[p];
    });
    EXPECT_GT(std::abs(naive), 4 * naiveSe) << "weights from the same batches: bias " << naive;
}

}  // namespace
}  // namespace tb
