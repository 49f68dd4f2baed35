// Sampling routines and their densities. Every sample* has a matching pdf*
// with the same measure; tests/sampling_test.cpp checks each by chi-square.
#pragma once

#include <span>
#include <vector>

#include "math.h"

namespace tb {

struct Vec2 {
    float x = 0, y = 0;
};

// Cosine-weighted hemisphere around +z (Malley's method, concentric disk).
Vec3 sampleCosineHemisphere(Vec2 u);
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
