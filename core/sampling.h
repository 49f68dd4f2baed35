// Sampling routines and their densities. Every sample* has a matching pdf*
// with the same measure; tests/sampling_test.cpp checks each by chi-square.
#pragma once

#include <algorithm>
#include <cmath>
#include <span>
#include <vector>

#include "math.h"

namespace tb {

struct Vec2 {
    float x = 0, y = 0;
};

// sin and cos of a in [-pi/4, pi/4] by Taylor polynomials (truncation error
// below 3e-8, under float rounding): the concentric map only needs that range.
inline void sinCosQuarter(float a, float* s, float* c) {
    const float a2 = a * a;
    *s = a * (1 + a2 * (-1.0f / 6 + a2 * (1.0f / 120 + a2 * (-1.0f / 5040 + a2 * (1.0f / 362880)))));
    *c = 1 + a2 * (-0.5f + a2 * (1.0f / 24 + a2 * (-1.0f / 720 + a2 * (1.0f / 40320))));
}

// Cosine-weighted hemisphere around +z: Malley's method on Shirley and Chiu's
// (1997) concentric disk. Hot in every integrator, hence inline.
inline Vec3 sampleCosineHemisphere(Vec2 u) {
    // Branch-free: which wedge of the square u falls in is a coin toss, and a
    // mispredicted branch costs more than computing with selects.
    const float sx = 2 * u.x - 1, sy = 2 * u.y - 1;
    const bool wedgeX = std::fabs(sx) > std::fabs(sy);
    const float r = wedgeX ? sx : sy, other = wedgeX ? sy : sx;
    const float ratio = r != 0 ? other / r : 0.0f;
    float s, c;
    sinCosQuarter((kPi / 4) * ratio, &s, &c);  // wedge X: phi = a; wedge Y: phi = pi/2 - a
    const float x = r * (wedgeX ? c : s), y = r * (wedgeX ? s : c);
    const float z = std::sqrt(std::max(0.0f, 1 - x * x - y * y));
    return {x, y, z};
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

// Power heuristic with beta = 2 (Veach 1997, eq. 9.13), for two strategies.
inline float powerHeuristic(float pdfA, float pdfB) {
    const float a = pdfA * pdfA, b = pdfB * pdfB;
    return a + b > 0 ? a / (a + b) : 0;
}

}  // namespace tb
