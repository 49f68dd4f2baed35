#include "experiments/repeat_stats.h"

#include <cmath>

namespace tb {

double studentT975(int dof) {
    static const double t[] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                               2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
                               2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
    if (dof < 1) return std::nan("");
    return dof <= 30 ? t[dof - 1] : 1.96;
}

namespace {

// The estimate from the repeats whose index is not `skip` (-1: all).
double estimate(const std::vector<const std::vector<float>*>& x, const std::vector<float>& ref, double refVariance, int skip) {
    const int R = int(x.size()) - (skip >= 0);
    double sum = 0;
    for (size_t p = 0; p < ref.size(); ++p) {
        double m = 0, q = 0;
        for (int r = 0; r < int(x.size()); ++r)
            if (r != skip) m += (*x[r])[p];
        m /= R;
        for (int r = 0; r < int(x.size()); ++r)
            if (r != skip) q += ((*x[r])[p] - m) * ((*x[r])[p] - m);
        const double d = m - ref[p];
        sum += d * d - q / (R - 1) / R;
    }
    return sum / double(ref.size()) - refVariance;
}

}  // namespace

Bias2 bias2OverRepeats(const std::vector<const std::vector<float>*>& repeats, const std::vector<float>& ref, double refVariance) {
    Bias2 b;
    const int R = int(repeats.size());
    b.value = b.lo = b.hi = std::nan("");
    if (R < 2 || ref.empty()) return b;
    b.value = estimate(repeats, ref, refVariance, -1);
    if (R < 3) return b;
    std::vector<double> loo(R);
    double mean = 0;
    for (int r = 0; r < R; ++r) mean += loo[r] = estimate(repeats, ref, refVariance, r);
    mean /= R;
    double ss = 0;
    for (double v : loo) ss += (v - mean) * (v - mean);
    const double se = std::sqrt((R - 1.0) / R * ss);
    b.lo = b.value - studentT975(R - 1) * se;
    b.hi = b.value + studentT975(R - 1) * se;
    return b;
}

}  // namespace tb
