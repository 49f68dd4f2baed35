// Statistics over the repeats of one measurement (independent renders of the
// same image with different seeds): the squared bias of their mean against a
// reference, with an interval that says whether it is distinguishable from 0.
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

}  // namespace tb
