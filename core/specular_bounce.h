// One camera-path bounce at a mirror or glass vertex (radiance transport),
// drawn at bounce d's lobe and direction dimensions: the photon mappers follow
// such chains from the eye to their first diffuse vertex, where they look up
// their maps. Returns false where the path ends (no valid direction).
#pragma once

#include "bsdf.h"
#include "sampler.h"
#include "scene.h"

namespace tb {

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

}  // namespace tb
