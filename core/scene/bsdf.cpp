#include "core/scene/bsdf.h"

#include <cmath>

namespace tb {

float fresnelDielectric(float cosThetaI, float eta) {
    cosThetaI = std::clamp(cosThetaI, -1.0f, 1.0f);
    if (cosThetaI < 0) {
        eta = 1 / eta;
        cosThetaI = -cosThetaI;
    }
    const float sin2T = (1 - cosThetaI * cosThetaI) / (eta * eta);
    if (sin2T >= 1) return 1;  // total internal reflection
    const float cosT = std::sqrt(std::max(0.0f, 1 - sin2T));
    const float rs = (cosThetaI - eta * cosT) / (cosThetaI + eta * cosT);
    const float rp = (eta * cosThetaI - cosT) / (eta * cosThetaI + cosT);
    return 0.5f * (rs * rs + rp * rp);
}

namespace {
inline bool sameSide(Vec3 ng, Vec3 a, Vec3 b) { return dot(ng, a) * dot(ng, b) > 0; }
}  // namespace

float bsdfEval(const Material& m, Vec3 ng, Vec3 wo, Vec3 wi, TransportMode) {
    if (m.isDelta()) return 0;
    return sameSide(ng, wo, wi) ? m.R * kInvPi : 0.0f;  // two-sided Lambertian
}

float bsdfPdf(const Material& m, Vec3 ng, Vec3 wo, Vec3 wi) {
    if (m.isDelta()) return 0;
    return sameSide(ng, wo, wi) ? std::fabs(dot(ng, wi)) * kInvPi : 0.0f;
}

std::optional<BsdfSample> bsdfSample(const Material& m, Vec3 ng, Vec3 wo, float uLobe, Vec2 u, TransportMode mode) {
    switch (m.type) {
        case MaterialType::Diffuse:
        case MaterialType::Luminaire:
            return sampleDiffuse(m.R, ng, wo, u);
        case MaterialType::Mirror: {
            const float cosO = dot(ng, wo);
            if (cosO == 0) return std::nullopt;
            BsdfSample s;
            s.wi = reflect(wo, ng);
            s.weight = m.R;
            s.pdfW = s.pdfRevW = 1;
            s.delta = true;
            return s;
        }
        case MaterialType::Dielectric: {
            const float cosO = dot(ng, wo);
            if (cosO == 0) return std::nullopt;
            const float F = fresnelDielectric(cosO, m.eta);
            BsdfSample s;
            s.delta = true;
            if (uLobe < F) {
                s.wi = reflect(wo, ng);
                s.weight = 1;  // F / F
                s.pdfW = s.pdfRevW = F;
                return s;
            }
            // Refraction (Snell). etaRel = n_t / n_i for light arriving along -wi... here
            // the relative index of the side wi enters over the side wo is on.
            const bool entering = cosO > 0;
            const float etaRel = entering ? m.eta : 1 / m.eta;
            const Vec3 n = entering ? ng : -ng;
            const float cosI = std::fabs(cosO);
            const float sin2T = (1 - cosI * cosI) / (etaRel * etaRel);
            if (sin2T >= 1) return std::nullopt;  // unreachable: F = 1 under TIR
            const float cosT = std::sqrt(1 - sin2T);
            s.wi = normalize(-wo / etaRel + n * (cosI / etaRel - cosT));
            // Radiance is compressed into the denser medium: L_t = L_i (eta_t/eta_i)^2 T,
            // so walking against the light divides by etaRel^2; importance is not scaled.
            s.weight = mode == TransportMode::Radiance ? 1 / (etaRel * etaRel) : 1.0f;
            s.pdfW = s.pdfRevW = 1 - F;  // Fresnel transmittance is reciprocal
            return s;
        }
    }
    return std::nullopt;
}

}  // namespace tb
