// Pearson's chi-square test with pooling of small cells, shared by the
// sampling tests (sampling_test.cpp, light_sampler_test.cpp): Mitsuba's
// chi2.py; incomplete gamma after Numerical Recipes, 3rd ed., 6.2.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <string>
#include <vector>

namespace tbtest {

inline double gammaPSeries(double a, double x) {
    double ap = a, term = 1 / a, sum = term;
    for (int n = 0; n < 100000; ++n) {
        ap += 1;
        term *= x / ap;
        sum += term;
        if (std::fabs(term) < std::fabs(sum) * 1e-16) break;
    }
    return sum * std::exp(-x + a * std::log(x) - std::lgamma(a));
}

inline double gammaQContinuedFraction(double a, double x) {
    const double tiny = 1e-300;
    double b = x + 1 - a, c = 1 / tiny, d = 1 / b, h = d;
    for (int i = 1; i < 100000; ++i) {
        const double an = -i * (i - a);
        b += 2;
        d = an * d + b;
        if (std::fabs(d) < tiny) d = tiny;
        c = b + an / c;
        if (std::fabs(c) < tiny) c = tiny;
        d = 1 / d;
        const double del = d * c;
        h *= del;
        if (std::fabs(del - 1) < 1e-16) break;
    }
    return std::exp(-x + a * std::log(x) - std::lgamma(a)) * h;
}

inline double gammaQ(double a, double x) {
    if (x <= 0) return 1;
    return x < a + 1 ? 1 - gammaPSeries(a, x) : gammaQContinuedFraction(a, x);
}

// P(X >= stat) for X ~ chi-square with dof degrees of freedom.
inline double chi2Survival(double stat, int dof) { return gammaQ(0.5 * dof, 0.5 * stat); }

struct Chi2Result {
    double stat = 0, p = 0;
    int dof = 0, pooledCells = 0;
    double observed = 0, expected = 0;
    std::string error;
    std::string describe() const {
        char buf[256];
        std::snprintf(buf, sizeof buf, "chi2 = %.1f, dof = %d, p = %.3g (%d cells pooled; %.0f observed, %.1f expected)%s%s",
                      stat, dof, p, pooledCells, observed, expected, error.empty() ? "" : ": ", error.c_str());
        return buf;
    }
};

// Pearson's test of observed against expected counts. Cells are visited in
// order of expected count; those below minExpected are pooled into one cell
// (and, while the pool is still below minExpected, the next ones too), as in
// Mitsuba's chi2.py. A sample in a cell of zero expected count fails at once.
inline Chi2Result chi2Test(const std::vector<double>& observed, const std::vector<double>& expected, double minExpected = 5) {
    Chi2Result r;
    std::vector<size_t> order(expected.size());
    std::iota(order.begin(), order.end(), size_t(0));
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return expected[a] < expected[b]; });
    double pooledObs = 0, pooledExp = 0;
    for (size_t i : order) {
        r.observed += observed[i];
        r.expected += expected[i];
        if (expected[i] <= 0) {
            if (observed[i] > 0) {
                r.error = std::to_string(observed[i]) + " samples in cell " + std::to_string(i) + " of zero density";
                r.p = 0;
                return r;
            }
            continue;
        }
        if (expected[i] < minExpected || (pooledExp > 0 && pooledExp < minExpected)) {
            pooledObs += observed[i];
            pooledExp += expected[i];
            ++r.pooledCells;
        } else {
            r.stat += (observed[i] - expected[i]) * (observed[i] - expected[i]) / expected[i];
            ++r.dof;
        }
    }
    if (pooledExp > 0) {  // kept even if below minExpected: its mass must not vanish
        r.stat += (pooledObs - pooledExp) * (pooledObs - pooledExp) / pooledExp;
        ++r.dof;
    }
    r.dof -= 1;  // the total is fixed
    r.p = r.dof > 0 ? chi2Survival(r.stat, r.dof) : 1;
    return r;
}

}  // namespace tbtest
