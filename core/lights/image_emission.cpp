#include "core/lights/image_emission.h"

#include <chrono>
#include <cmath>

#include "core/scene/bsdf.h"

namespace tb {

std::unique_ptr<EmissionDistribution> imageDrivenEmission(const RenderContext& ctx, const LightSampler& nee, int paths,
                                                          float powerFloor) {
    return imageDrivenEmission(ctx, nee, paths, powerFloor, ImageTarget::AllLight);
}

std::unique_ptr<EmissionDistribution> imageDrivenEmission(const RenderContext& ctx, const LightSampler& nee, int paths,
                                                          float powerFloor, ImageTarget target) {
    const Scene& scene = ctx.scene;
    const int n = scene.lightCount();
    if (n <= 1) return std::make_unique<EmissionDistribution>(scene);  // nothing to choose: bit-identical to power
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<double> contribution(n, 0.0);
    const int W = ctx.camera.width(), H = ctx.camera.height();
    for (int k = 0; k < paths; ++k) {
        Rng rng(ctx.seed, 0x1ED5, uint64_t(k));
        Ray ray = ctx.camera.generateRay(rng.uniform() * float(W), rng.uniform() * float(H));
        float beta = 1;
        bool pastVisiblePoint = target == ImageTarget::AllLight;  // IndirectLight: after the first non-delta vertex
        for (int depth = 0; depth < ctx.maxBounces; ++depth) {
            const auto hit = scene.intersect(ray);
            if (!hit) break;
            const Material& m = scene.material(hit->prim);
            const Vec3 wo = -ray.d;
            const float uLight = rng.uniform(), ul0 = rng.uniform(), ul1 = rng.uniform();
            if (!m.isDelta() && pastVisiblePoint) {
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
            pastVisiblePoint = pastVisiblePoint || !m.isDelta();
            const float uLobe = rng.uniform(), u0 = rng.uniform(), u1 = rng.uniform();
            const auto bs = bsdfSample(m, hit->ng, wo, uLobe, {u0, u1}, TransportMode::Radiance);
            if (!bs || bs->weight <= 0) break;
            beta *= bs->weight;
            ray = spawnRay(hit->p, hit->ng, bs->wi);
        }
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return std::make_unique<EmissionDistribution>(scene, contribution, powerFloor, paths, seconds);
}

ParamSpec lightPathsParam() {
    return {"light_paths", "image", "luminaire choice of light subpaths (photons): image (estimated contribution to the image) or power"};
}

EmissionKind lightPathsFrom(const ParamMap& params) { return parseEmissionKind(params.getString("light_paths"), "light_paths"); }

}  // namespace tb
