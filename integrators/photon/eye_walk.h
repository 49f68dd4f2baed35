// The camera side of photon mapping: a camera path follows mirror and glass
// vertices exactly (radiance transport, drawn at bounce d's lobe and
// direction dimensions), adds the emission it sees along that specular chain,
// and stops at its first non-delta vertex, where the photon mapper estimates
// the rest (Jensen 2001, ch. 9). A path has at most N = --max-bounces events.
#pragma once

#include "core/render/integrator.h"
#include "core/sampling/sampler.h"
#include "core/scene/bsdf.h"
#include "core/scene/scene.h"

namespace tb {

// One specular bounce; false where the path ends (no valid direction).
inline bool followSpecularBounce(const Material& m, const SurfaceHit& hit, Vec3 wo, Sampler& sampler, int d,
                                 float& beta, Ray& ray) {
    const float uLobe = sampler.get1D(dims::camera(d, dims::kLobe));
    const Vec2 u = sampler.get2D(dims::camera(d, dims::kDirection));
    const auto bs = bsdfSample(m, hit.ng, wo, uLobe, u, TransportMode::Radiance);
    if (!bs || bs->weight <= 0) return false;
    beta *= bs->weight;
    ray = spawnRay(hit.p, hit.ng, bs->wi);
    return true;
}

// The walk from `ray` (event d = 0 is its first hit). Per segment,
// `segment(ray, hit, d, beta, L)` may account for a medium before the hit and
// returns false to end the path there; at the first non-delta surface vertex
// `atDiffuse(hit, m, wo, d, beta, L)` adds its estimate. Both add beta-weighted
// terms to L themselves. Returns L.
template <class Segment, class AtDiffuse>
float eyeWalk(const RenderContext& ctx, Ray ray, Sampler& sampler, Segment&& segment, AtDiffuse&& atDiffuse) {
    const Scene& scene = ctx.scene;
    float L = 0, beta = 1;
    for (int d = 0;; ++d) {
        const auto hit = scene.intersect(ray);
        if (!segment(ray, hit, d, beta, L)) break;
        if (!hit) break;
        const Material& m = scene.material(hit->prim);
        const Vec3 wo = -ray.d;
        L += beta * emittedRadiance(m, hit->ng, wo);  // every event so far was specular
        if (d >= ctx.maxBounces) break;
        if (m.isDelta()) {
            if (!followSpecularBounce(m, *hit, wo, sampler, d, beta, ray)) break;
            continue;
        }
        atDiffuse(*hit, m, wo, d, beta, L);
        break;
    }
    return L;
}

}  // namespace tb
