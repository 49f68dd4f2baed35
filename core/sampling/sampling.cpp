#include "core/sampling/sampling.h"

#include <algorithm>
#include <cmath>

namespace tb {

Vec3 sampleUniformSphere(Vec2 u) {
    const float z = 1 - 2 * u.x;
    const float r = std::sqrt(std::max(0.0f, 1 - z * z));
    const float phi = 2 * kPi * u.y;
    return {r * std::cos(phi), r * std::sin(phi), z};
}

Vec3 sampleTriangle(Vec3 a, Vec3 b, Vec3 c, Vec2 u) {
    const float su = std::sqrt(u.x);
    const float b0 = 1 - su, b1 = u.y * su;
    return a * b0 + b * b1 + c * (1 - b0 - b1);
}

Distribution1D::Distribution1D(std::span<const double> weights) {
    const size_t n = weights.size();
    cdf_.resize(n);
    pmf_.resize(n);
    total_ = 0;
    for (double w : weights) total_ += w;
    double acc = 0;
    for (size_t i = 0; i < n; ++i) {
        const double p = total_ > 0 ? weights[i] / total_ : 1.0 / double(n);
        pmf_[i] = static_cast<float>(p);
        acc += p;
        cdf_[i] = static_cast<float>(acc);
    }
    if (n > 0) cdf_[n - 1] = 1.0f;
}

int Distribution1D::sample(float u, float* pmf, float* uRemapped) const {
    const auto it = std::upper_bound(cdf_.begin(), cdf_.end(), u);
    int i = static_cast<int>(std::min<ptrdiff_t>(it - cdf_.begin(), ptrdiff_t(cdf_.size()) - 1));
    while (pmf_[i] == 0 && i > 0) --i;  // never return a zero-weight item
    if (pmf) *pmf = pmf_[i];
    if (uRemapped) {
        const float lo = i > 0 ? cdf_[i - 1] : 0.0f;
        *uRemapped = std::min((u - lo) / pmf_[i], 0x1.fffffep-1f);
    }
    return i;
}

}  // namespace tb
