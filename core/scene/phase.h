// Henyey-Greenstein phase function (Henyey and Greenstein 1941; pbrt-v4 sec. 11.3.1).
// Directions as for BSDFs: wo points back toward the previous vertex, wi to the
// next one, so the scattering angle theta is between -wo and wi:
//   p(cos theta) = (1 - g^2) / (4 pi (1 + g^2 - 2 g cos theta)^(3/2)),
// normalised over the sphere; g > 0 scatters forward.
// Sampling inverts the CDF of cos theta exactly:
//   cos theta = (1 + g^2 - ((1 - g^2) / (1 - g + 2 g u))^2) / (2 g)   (g != 0),
//   cos theta = 1 - 2 u                                                  (g ~ 0).
#pragma once

#include <cmath>

#include "core/util/math.h"
#include "core/sampling/sampling.h"

namespace tb {

inline float henyeyGreenstein(float cosTheta, float g) {
    const float denom = 1 + g * g - 2 * g * cosTheta;
    return (1 - g * g) / (4 * kPi * denom * std::sqrt(std::max(denom, 1e-12f)));
}

inline float phaseEval(float g, Vec3 wo, Vec3 wi) { return henyeyGreenstein(-dot(wo, wi), g); }

// cos theta for u in [0, 1).
inline float sampleHgCosTheta(float g, float u) {
    if (std::fabs(g) < 1e-3f) return 1 - 2 * u;
    const float s = (1 - g * g) / (1 - g + 2 * g * u);
    return std::clamp((1 + g * g - s * s) / (2 * g), -1.0f, 1.0f);
}

struct PhaseSample {
    Vec3 wi;
    float pdfW = 0;  // equals p: the sample's weight p / pdf is 1
};

inline PhaseSample samplePhase(float g, Vec3 wo, Vec2 u) {
    const float cosT = sampleHgCosTheta(g, u.x);
    const float sinT = std::sqrt(std::max(0.0f, 1 - cosT * cosT));
    const float phi = 2 * kPi * u.y;
    const Frame f(-wo);
    PhaseSample s;
    s.wi = normalize(f.toWorld({sinT * std::cos(phi), sinT * std::sin(phi), cosT}));
    s.pdfW = henyeyGreenstein(cosT, g);
    return s;
}

}  // namespace tb
