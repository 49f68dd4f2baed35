#include "core/lights/emission.h"

#include <algorithm>
#include <cmath>

#include "core/render/params.h"

namespace tb {

EmissionKind parseEmissionKind(const std::string& value, const std::string& param) {
    if (value == "power") return EmissionKind::Power;
    if (value == "image") return EmissionKind::Image;
    throw ParamError("parameter '" + param + "': expected power or image, got '" + value + "'");
}

const char* emissionName(EmissionKind kind) { return kind == EmissionKind::Power ? "power" : "image"; }

EmissionDistribution::EmissionDistribution(const Scene& scene) : scene_(scene) {}

EmissionDistribution::EmissionDistribution(const Scene& scene, const std::vector<double>& contribution, float powerFloor,
                                           int paths, double seconds)
    : scene_(scene), seconds_(seconds), paths_(paths) {
    const int n = scene.lightCount();
    double total = 0;
    for (double c : contribution) total += c;
    if (!(total > 0)) return;  // the estimate saw no light: keep power
    std::vector<double> w(n);
    const double power = scene.totalLightPower();
    for (int i = 0; i < n; ++i) {
        const double phi = scene.lightPickPmf(scene.lightPrim(i));
        w[i] = (1 - powerFloor) * contribution[i] / total + powerFloor * (power > 0 ? phi : 1.0 / n);
    }
    dist_ = Distribution1D(w);
    kind_ = EmissionKind::Image;
}

float EmissionDistribution::pmf(int light) const {
    return kind_ == EmissionKind::Power ? scene_.lightPickPmf(scene_.lightPrim(light)) : dist_.pmf(light);
}

int EmissionDistribution::lightsHolding(double mass) const {
    std::vector<float> p(scene_.lightCount());
    for (int i = 0; i < scene_.lightCount(); ++i) p[i] = pmf(i);
    std::sort(p.begin(), p.end(), std::greater<>());
    double acc = 0;
    for (size_t i = 0; i < p.size(); ++i)
        if ((acc += p[i]) >= mass) return static_cast<int>(i) + 1;
    return static_cast<int>(p.size());
}

double EmissionDistribution::leastPowerShareRatio() const {
    double least = 1;
    for (int i = 0; i < scene_.lightCount(); ++i) {
        const double share = scene_.lightPickPmf(scene_.lightPrim(i));
        if (share > 0) least = std::min(least, double(pmf(i)) / share);
    }
    return least;
}

LightPoint EmissionDistribution::sampleByImage(float uLight, Vec2 u) const {
    LightPoint lp;
    float pmf = 0;
    const int li = dist_.sample(uLight, &pmf);
    const int prim = scene_.lightPrim(li);
    const Primitive& pr = scene_.primitive(prim);
    samplePrimitiveArea(pr, u, &lp.p, &lp.ng);
    lp.Le = pr.material.Le;
    lp.pdfA = pmf / pr.area;
    lp.prim = prim;
    return lp;
}

void reportLightPaths(const EmissionDistribution& emission, IntegratorStats& st) {
    st.text["light_paths"] = emissionName(emission.kind());
    if (emission.kind() != EmissionKind::Image) return;
    st.numbers["light_paths_estimate_ms"] = emission.estimateSeconds() * 1e3;
    st.numbers["light_paths_estimate_paths"] = emission.estimatePaths();
    st.numbers["light_paths_lights_for_80_percent"] = emission.lightsHolding(0.8);
    st.numbers["light_paths_least_pmf_over_power_share"] = emission.leastPowerShareRatio();
}

}  // namespace tb
