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

void combineBatches(const std::vector<std::vector<std::vector<float>>>& x, int width, int height, std::vector<float>& image,
                    std::vector<float>& variance) {
    const size_t J = x.size(), B = x[0].size(), n = x[0][0].size();
    image.assign(n, 0), variance.assign(n, 0);
    // Mean and variance of the mean over batches [b0, b1) of estimator j at pixel i.
    auto moments = [&](size_t j, size_t i, size_t b0, size_t b1, double& m, double& v) {
        m = 0;
        for (size_t b = b0; b < b1; ++b) m += x[j][b][i];
        m /= double(b1 - b0);
        double q = 0;
        for (size_t b = b0; b < b1; ++b) q += (x[j][b][i] - m) * (x[j][b][i] - m);
        v = q / (double(b1 - b0) * double(b1 - b0 - 1));
    };
    if (J == 1) {
        for (size_t i = 0; i < n; ++i) {
            double m, v;
            moments(0, i, 0, B, m, v);
            image[i] = float(m), variance[i] = float(v);
        }
        return;
    }
    const size_t H = B / 2;
    // m[h][j][i], v[h][j][i]: half h's mean and variance of the mean; vw: v averaged over the
    // 3 x 3 pixels around i (clamped at the border), what the weights use.
    std::vector<std::vector<std::vector<double>>> m(2, std::vector<std::vector<double>>(J, std::vector<double>(n))), v = m, vw = m;
    for (size_t h = 0; h < 2; ++h)
        for (size_t j = 0; j < J; ++j)
            for (size_t i = 0; i < n; ++i) moments(j, i, h * H, (h + 1) * H, m[h][j][i], v[h][j][i]);
    for (size_t h = 0; h < 2; ++h)
        for (size_t j = 0; j < J; ++j)
            for (int y = 0; y < height; ++y)
                for (int xx = 0; xx < width; ++xx) {
                    double s = 0;
                    int k = 0;
                    for (int dy = -1; dy <= 1; ++dy)
                        for (int dx = -1; dx <= 1; ++dx) {
                            const int yy = y + dy, xs = xx + dx;
                            if (yy < 0 || yy >= height || xs < 0 || xs >= width) continue;
                            s += v[h][j][size_t(yy) * width + xs], ++k;
                        }
                    vw[h][j][size_t(y) * width + xx] = s / k;
                }
    for (size_t i = 0; i < n; ++i) {
        double c = 0, var = 0;
        for (size_t h = 0; h < 2; ++h) {
            const size_t other = 1 - h;
            double wsum = 0;
            for (size_t j = 0; j < J; ++j) wsum += 1.0 / (vw[other][j][i] + 1e-30);
            for (size_t j = 0; j < J; ++j) {
                const double w = 1.0 / (vw[other][j][i] + 1e-30) / wsum;
                c += 0.5 * w * m[h][j][i];
                var += 0.25 * w * w * v[h][j][i];
            }
        }
        image[i] = float(c), variance[i] = float(var);
    }
}

}  // namespace tb
