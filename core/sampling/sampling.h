// Sampling routines and their densities. Every sample* has a matching pdf*
// with the same measure; tests/sampling_test.cpp checks each by chi-square.
#pragma once

#include <algorithm>
#include <cmath>
#include <span>
#include <vector>

#include "core/util/math.h"

namespace tb {

struct Vec2 {
    float x = 0, y = 0;
};

// sin and cos of 2 pi t, t in [0, 1), from a table with linear interpolation:
// 4096 intervals, error <= (2 pi / 4096)^2 / 8 = 2.9e-7. A table load is a
// few cycles; a polynomial is a long dependent chain, and this sits on the
// critical path from one hit to the next ray.
inline constexpr int kSinTableSize = 4096;

namespace detail {
// sin in double by its Taylor series after reduction to [-pi, pi]: exact to
// double rounding, and usable in constant expressions.
constexpr double constexprSin(double x) {
    constexpr double pi = 3.14159265358979323846;
    while (x > pi) x -= 2 * pi;
    double term = x, sum = x;
    for (int k = 1; k < 30; ++k) {
        term *= -x * x / ((2 * k) * (2 * k + 1));
        sum += term;
    }
    return sum;
}
struct SinTable {
    float v[kSinTableSize + kSinTableSize / 4 + 1];
};
constexpr SinTable makeSinTable() {
    SinTable t{};
    for (int i = 0; i <= kSinTableSize + kSinTableSize / 4; ++i)
        t.v[i] = float(constexprSin(2 * 3.14159265358979323846 * i / kSinTableSize));
    return t;
}
}  // namespace detail

// sin(2 pi i / N) for i in [0, 5N/4]: the last quarter serves cos.
alignas(64) inline constexpr detail::SinTable kSinTable = detail::makeSinTable();

inline void sinCos2Pi(float t, float* s, float* c) {
    const float x = t * float(kSinTableSize);
    const int i = std::min(static_cast<int>(x), kSinTableSize - 1);
    const float f = x - float(i);
    const float* T = kSinTable.v;
    *s = T[i] + f * (T[i + 1] - T[i]);
    const int j = i + kSinTableSize / 4;  // cos(a) = sin(a + pi/2)
    *c = T[j] + f * (T[j + 1] - T[j]);
}

// Cosine-weighted hemisphere around +z (Malley's method on the polar map of
// the disk: r = sqrt(u1), phi = 2 pi u2). The polar map needs no division and
// its distortion is irrelevant to independent samples. Inline: hot in every
// integrator.
inline Vec3 sampleCosineHemisphere(Vec2 u) {
    float s, c;
    sinCos2Pi(u.y, &s, &c);
    const float r = std::sqrt(u.x);
    return {r * c, r * s, std::sqrt(std::max(0.0f, 1 - u.x))};
}

inline float pdfCosineHemisphere(float cosTheta) { return cosTheta > 0 ? cosTheta * kInvPi : 0; }

// Uniform point on the unit sphere.
Vec3 sampleUniformSphere(Vec2 u);
inline float pdfUniformSphere() { return 0.25f * kInvPi; }

// Uniform point on triangle (a, b, c) (Heitz 2019 low-distortion map is not
// needed here; the square-root parameterisation of Shirley is).
Vec3 sampleTriangle(Vec3 a, Vec3 b, Vec3 c, Vec2 u);

// Piecewise-constant 1-D distribution over n discrete items (e.g. lights by power).
class Distribution1D {
public:
    Distribution1D() = default;
    explicit Distribution1D(std::span<const double> weights);
    // Index with probability weight / total; u is remapped to [0,1) for reuse.
    int sample(float u, float* pmf = nullptr, float* uRemapped = nullptr) const;
    float pmf(int i) const { return pmf_[i]; }
    int size() const { return static_cast<int>(pmf_.size()); }
    double total() const { return total_; }

private:
    std::vector<float> cdf_, pmf_;
    double total_ = 0;
};

// Balance heuristic (Veach 1997, eq. 9.10), for two strategies of one sample each.
inline float balanceHeuristic(float pdfA, float pdfB) { return pdfA + pdfB > 0 ? pdfA / (pdfA + pdfB) : 0; }

// Power heuristic with beta = 2 (Veach 1997, eq. 9.13), for two strategies.
inline float powerHeuristic(float pdfA, float pdfB) {
    const float a = pdfA * pdfA, b = pdfB * pdfB;
    return a + b > 0 ? a / (a + b) : 0;
}

}  // namespace tb
