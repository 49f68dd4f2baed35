// Scattering at a surface for the four workshop materials.
// Conventions (as SmallVCM's bsdf.hxx): wo is the fixed direction (toward the
// previous path vertex), wi the generated one; both point away from the
// surface. ng is the primitive's front (geometric) normal; with flat quads and
// analytic spheres the shading normal equals it, so the adjoint shading-normal
// correction is 1 and only refraction differs between the two modes.
// f is the BSDF value; for delta lobes sample() returns weight = f|cos|/pdf and
// pdf = the discrete lobe probability (Veach 1997, sec. 5.3; pbrt convention).
#pragma once

#include <optional>

#include "core/util/math.h"
#include "core/sampling/sampling.h"
#include "core/input/scene_desc.h"

namespace tb {

// Radiance: the path walks against the light (camera paths). Importance: with
// the light (light paths). Refraction scales radiance by 1/eta^2 only in the
// first (Veach 1997, sec. 5.2).
enum class TransportMode { Radiance, Importance };

struct BsdfSample {
    Vec3 wi;
    float weight = 0;   // f * |cos(wi, ng)| / pdfW
    float pdfW = 0;     // density of wi given wo (lobe probability for delta)
    float pdfRevW = 0;  // density of wo given wi, for bidirectional MIS
    bool delta = false;
};

// Fresnel reflectance of a smooth dielectric; cosThetaI > 0 on the side eta
// is measured against (eta = n_inside / n_outside).
float fresnelDielectric(float cosThetaI, float eta);

float bsdfEval(const Material& m, Vec3 ng, Vec3 wo, Vec3 wi, TransportMode mode);
float bsdfPdf(const Material& m, Vec3 ng, Vec3 wo, Vec3 wi);
std::optional<BsdfSample> bsdfSample(const Material& m, Vec3 ng, Vec3 wo, float uLobe, Vec2 u, TransportMode mode);

// Two-sided Lambertian sampling (cosine-weighted on wo's side); also the
// whole BSDF on scenes without delta materials, hence inline.
// `frame` is Frame(ng); the lobe on the back side mirrors z.
inline std::optional<BsdfSample> sampleDiffuse(float R, const Frame& frame, Vec3 wo, Vec2 u) {
    const float cosO = dot(frame.n, wo);
    if (cosO == 0) return std::nullopt;
    const Vec3 local = sampleCosineHemisphere(u);
    if (local.z <= 0) return std::nullopt;
    BsdfSample s;
    s.wi = frame.s * local.x + frame.t * local.y + frame.n * (cosO > 0 ? local.z : -local.z);
    s.weight = R;  // (R / pi) cos / (cos / pi)
    s.pdfW = local.z * kInvPi;
    s.pdfRevW = std::fabs(cosO) * kInvPi;
    return s;
}
inline std::optional<BsdfSample> sampleDiffuse(float R, Vec3 ng, Vec3 wo, Vec2 u) {
    return sampleDiffuse(R, Frame(ng), wo, u);
}

// Radiance leaving a luminaire toward w (front face only).
inline float emittedRadiance(const Material& m, Vec3 ng, Vec3 w) {
    return m.type == MaterialType::Luminaire && dot(ng, w) > 0 ? m.Le : 0.0f;
}

inline Vec3 reflect(Vec3 wo, Vec3 n) { return n * (2 * dot(wo, n)) - wo; }

}  // namespace tb
