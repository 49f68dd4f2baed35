// Which luminaire a light subpath (or a photon) starts from.
//
//   power  by emitted power Le pi A (Scene::sampleLightPoint, bit for bit)
//   image  by an estimate C_l of each luminaire's contribution to the image
//          (core/lights/image_emission.h makes it from a short
//          pass of camera paths). The pmf is (1 - f) C_l / sum C + f Phi_l / Phi, with a power
//          floor f (default 0.1) so that every luminaire keeps a non-zero
//          probability and the estimators stay unbiased. (The same idea as
//          importance-driven photon emission, e.g. Peter and Pietrek 1998,
//          reduced to one number per luminaire.)
//
// Light subpaths and photons start from it through sampleEmittedRay
// (emitted_ray.h), whose weight divides by its pdfA; the photon tracer passes
// none (by power).
#pragma once

#include <string>
#include <vector>

#include "core/render/integrator.h"
#include "core/lights/light_sampler.h"
#include "core/sampling/sampling.h"

namespace tb {

enum class EmissionKind : uint8_t { Power, Image };
EmissionKind parseEmissionKind(const std::string& value, const std::string& param);
const char* emissionName(EmissionKind kind);

class EmissionDistribution {
public:
    // By power (what Scene does). One-light scenes are always this.
    explicit EmissionDistribution(const Scene& scene);
    // By image: each light's estimated contribution (from `paths` camera paths,
    // in `seconds`) mixed with its power share, weight powerFloor. An
    // estimate that saw no light keeps power.
    EmissionDistribution(const Scene& scene, const std::vector<double>& contribution, float powerFloor, int paths,
                         double seconds);

    EmissionKind kind() const { return kind_; }
    LightPoint sampleLightPoint(float uLight, Vec2 u) const {
        if (kind_ == EmissionKind::Power) return scene_.sampleLightPoint(uLight, u);
        return sampleByImage(uLight, u);
    }
    float pdfA(int prim) const {  // 0 if not a light
        if (kind_ == EmissionKind::Power) return scene_.lightPdfA(prim);
        const int li = scene_.lightIndex(prim);
        return li < 0 ? 0.0f : dist_.pmf(li) / scene_.primitive(prim).area;
    }
    float pmf(int light) const;
    double estimateSeconds() const { return seconds_; }
    int estimatePaths() const { return paths_; }
    // Fewest luminaires holding `mass` of the probability: how concentrated it is.
    int lightsHolding(double mass) const;
    // min over luminaires of pmf / power share: >= the power floor (1 by power).
    double leastPowerShareRatio() const;

private:
    LightPoint sampleByImage(float uLight, Vec2 u) const;
    const Scene& scene_;
    EmissionKind kind_ = EmissionKind::Power;
    Distribution1D dist_;  // over light indices (kind Image)
    double seconds_ = 0;
    int paths_ = 0;
};

// The choice and, for `image`, the estimate's cost, its concentration and the
// floor it kept, under "light_paths*" keys (bdpt, lt and the photon mappers
// report it alike).
void reportLightPaths(const EmissionDistribution& emission, IntegratorStats& st);

}  // namespace tb
