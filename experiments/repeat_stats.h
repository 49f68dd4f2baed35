// Statistics over independent renders of the same image (different seeds):
// the squared bias of the repeats' mean against a reference, with an interval
// that says whether it is distinguishable from 0; and a reference made of
// independent batches of one or several unbiased estimators.
#pragma once

#include <vector>

namespace tb {

// The two-sided 95% quantile of Student's t with `dof` degrees of freedom
// (exact to 3 digits; 1.96 beyond 30).
double studentT975(int dof);

struct Bias2 {
    double value = 0;  // the estimate, NaN with fewer than 2 repeats
    double lo = 0, hi = 0;  // 95% interval (jackknife over repeats), NaN with fewer than 3
    // The interval holds 0: the bias is not distinguishable from the noise.
    bool zeroInside() const { return lo <= 0 && hi >= 0; }
};

// Squared bias of R repeats x_r (each a whole image) against ref:
//   bias^2 = mean_p [(m_p - ref_p)^2 - s_p^2 / R] - refVariance,
// m_p and s_p^2 the mean and unbiased variance over repeats at pixel p, and
// refVariance the pixel mean of the reference's own variance (its noise adds
// to every squared error). Unbiased for mean_p E[m_p - t_p]^2, t the truth.
// Interval: the delete-one jackknife over repeats (Efron and Tibshirani 1993,
// ch. 11), theta +- t_{R-1} se, se^2 = (R-1)/R sum_r (theta_(r) - theta_(.))^2.
Bias2 bias2OverRepeats(const std::vector<const std::vector<float>*>& repeats, const std::vector<float>& ref, double refVariance);

// The per-pixel combination of a reference's estimators, each given as B
// independent batches. One estimator: the mean of its batches, and variance
// the variance of that mean, sum_k (x_k - m)^2 / (B (B - 1)). Several:
// inverse-variance weights per pixel, cross-fitted so that no weight depends
// on the values it weighs (a weight estimated from the same batches
// correlates with them and biases the result): the batches split into
// halves h = 1, 2; half h's estimators are combined with weights w_j
// proportional to 1 / s^2_j from the other half, c = (c_1 + c_2) / 2, and its
// variance is (V_1 + V_2) / 4 with V_h = sum_j w_j^2 s^2_j(h). s^2_j, the
// variance of estimator j's half-mean from its batches' spread, is averaged
// over the 3 x 3 pixels around each one for the weights: from 4 batches
// alone, a pixel beside a small light that a path tracer's half happens
// never to hit has s^2 = 0 and would take all the weight (on the atlas's
// scene4 that made the reference 30x noisier than with the average).
// x[j][b]: batch b of estimator j (a width x height image, row-major); every
// estimator has the same number B of batches (B >= 2; with several, B even, >= 4).
void combineBatches(const std::vector<std::vector<std::vector<float>>>& x, int width, int height, std::vector<float>& image,
                    std::vector<float>& variance);

}  // namespace tb
