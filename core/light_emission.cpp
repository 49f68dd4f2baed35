#include "light_emission.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "bsdf.h"
#include "params.h"

namespace tb {

EmissionKind parseEmissionKind(const std::string& value, const std::string& param) {
    if (value == "power") return EmissionKind::Power;
    if (value == "image") return EmissionKind::Image;
    throw ParamError("parameter '" + param + "': expected power or image, got '" + value + "'");
}

const char* emissionName(EmissionKind kind) { return kind == EmissionKind::Power ? "power" : "image"; }

EmissionDistribution::EmissionDistribution(const Scene& scene) : scene_(scene) {}

EmissionDistribution::EmissionDistribution(const RenderContext& ctx, const LightSampler& nee, int paths,
                                           float powerFloor)
    : scene_(ctx.scene) {
    const Scene& scene = ctx.scene;
    const int n = scene.lightCount();
    if (n <= 1) return;  // nothing to choose: stay bit-identical to power
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<double> contribution(n, 0.0);
    const int W = ctx.camera.width(), H = ctx.camera.height();
    for (int k = 0; k < paths; ++k) {
        Rng rng(ctx.seed, 0x1ED5, uint64_t(k));
        Ray ray = ctx.camera.generateRay(rng.uniform() * float(W), rng.uniform() * float(H));
        float beta = 1;
        for (int depth = 0; depth < ctx.maxBounces; ++depth) {
            const auto hit = scene.intersect(ray);
            if (!hit) break;
            const Material& m = scene.material(hit->prim);
            const Vec3 wo = -ray.d;
            const float uLight = rng.uniform(), ul0 = rng.uniform(), ul1 = rng.uniform();
            if (!m.isDelta()) {
                const LightPoint lp = nee.sampleLightPoint(hit->p, hit->ng, uLight, {ul0, ul1});
                if (lp.pdfA > 0) {
                    const Vec3 d = lp.p - hit->p;
                    const float dist2 = lengthSquared(d);
                    const Vec3 wi = d / std::sqrt(dist2);
                    const float cosL = -dot(lp.ng, wi);
                    const float f = bsdfEval(m, hit->ng, wo, wi, TransportMode::Radiance);
                    if (cosL > 0 && f > 0 && !scene.occluded(spawnRayTo(hit->p, hit->ng, lp.p, lp.ng)))
                        contribution[scene.lightIndex(lp.prim)] +=
                            double(beta) * f * std::fabs(dot(hit->ng, wi)) * cosL * lp.Le / (dist2 * lp.pdfA);
                }
            }
            const float uLobe = rng.uniform(), u0 = rng.uniform(), u1 = rng.uniform();
            const auto bs = bsdfSample(m, hit->ng, wo, uLobe, {u0, u1}, TransportMode::Radiance);
            if (!bs || bs->weight <= 0) break;
            beta *= bs->weight;
            ray = spawnRay(hit->p, hit->ng, bs->wi);
        }
    }
    double total = 0;
    for (double c : contribution) total += c;
    paths_ = paths;
    seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!(total > 0)) return;  // the pass saw no light: keep power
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
}

}  // namespace tb
