#include "integrators/bidirectional/subpath.h"

#include <cmath>

#include "core/lights/emitted_ray.h"
#include "core/render/random_walk.h"
#include "core/scene/phase.h"

namespace tb {

namespace {

// Discrete lobe probability of a delta surface scattering wo into wi.
float deltaLobeProb(const Material& m, Vec3 ng, Vec3 wo, Vec3 wi) {
    if (m.type == MaterialType::Mirror) return 1;
    const float F = fresnelDielectric(dot(ng, wo), m.eta);
    return dot(ng, wo) * dot(ng, wi) > 0 ? F : 1 - F;
}

// A subpath's random numbers: bounce b (after vertex b + 1) at its slots of
// the camera or light layout (core/sampling/sampler.h).
struct SubpathDraws {
    Sampler& sampler;
    TransportMode mode;
    int dim(int bounce, dims::Slot s) const {
        return mode == TransportMode::Radiance ? dims::camera(bounce, s) : dims::light(bounce, s);
    }
    float lobe(int bounce) { return sampler.get1D(dim(bounce, dims::kLobe)); }
    Vec2 direction(int bounce) { return sampler.get2DPolar(dim(bounce, dims::kDirection)); }
    float roulette(int bounce) { return sampler.get1D(dim(bounce, dims::kRoulette)); }
};

// Appends a vertex per surface hit and, with kMedia, per real collision in a
// medium, up to maxVertices. Densities are evaluated from vertex positions
// (pdfArea), not from the sampled directions, so the MIS weight of a path is
// one function of its vertices whichever strategy produced it.
template <bool kSpecular, bool kMedia>
struct SubpathVisitor {
    const RenderContext& ctx;
    Subpath& path;
    int maxVertices;
    SubpathDraws& draws;

    // The densities of the new last vertex k and the reverse density of k - 2
    // (its segment's transmittance, kept by k - 1, reused).
    void link(int k) {
        PathVertex& v = path.v[k];
        PathVertex& prev = path.v[k - 1];
        v.Tprev = kMedia ? segmentT(ctx, prev, v) : 1.0f;
        v.pdfFwd = pdfArea(ctx, prev, k >= 2 ? &path.v[k - 2] : nullptr, v, false, v.Tprev);
        v.pdfRev = 0;
        if (k >= 2) path.v[k - 2].pdfRev = pdfArea(ctx, prev, &v, path.v[k - 2], false, prev.Tprev);
    }

    bool surface(const SurfaceHit& hit, const Material& m, Vec3 wo, int, float beta) {
        const int k = path.size++;
        PathVertex& v = path.v[k];
        v.type = PathVertex::Type::Surface;
        v.p = hit.p;
        v.ng = hit.ng;
        v.wo = wo;
        v.beta = beta;
        v.prim = hit.prim;
        v.material = &m;
        v.medium = nullptr;
        v.delta = kSpecular && m.isDelta();
        link(k);
        return path.size < maxVertices;
    }

    // Delta tracking up to the surface hit; a real collision is a medium
    // vertex, where beta takes the albedo and the phase function (weight 1)
    // gives the next direction, at the bounce's direction slot.
    MediumStep medium(Ray& ray, float tHit, int bounce, float& beta) {
        const auto mi = sampleCollision(ctx.scene.media(), ray, tHit, draws.sampler.rng());
        if (!mi) return MediumStep::Passed;
        beta *= mi->medium->albedo();
        const int k = path.size++;
        PathVertex& v = path.v[k];
        v.type = PathVertex::Type::Medium;
        v.p = mi->p;
        v.ng = Vec3{0, 0, 0};
        v.wo = -ray.d;
        v.beta = beta;
        v.prim = -1;
        v.material = nullptr;
        v.medium = mi->medium;
        v.sigmaT = mi->medium->sigmaT(mi->p);
        v.delta = false;
        link(k);
        if (path.size >= maxVertices || !(beta > 0)) return MediumStep::Ended;
        const Vec2 u = draws.sampler.get2D(draws.dim(bounce, dims::kDirection));
        ray = {mi->p, samplePhase(mi->medium->g(), v.wo, u).wi, INFINITY};
        return MediumStep::Scattered;
    }
};

template <bool kSpecular, bool kMedia>
void walk(const RenderContext& ctx, Ray ray, SubpathDraws& draws, float beta, int maxVertices, TransportMode mode,
          Subpath& path) {
    SubpathVisitor<kSpecular, kMedia> visit{ctx, path, maxVertices, draws};
    randomWalk<kSpecular, kMedia>(ctx.scene, ray, beta, mode, Roulette::None, draws, visit);
}

// The walk after the endpoint (path.size == 1), without Russian roulette.
void subpathWalk(const RenderContext& ctx, Ray ray, Sampler& sampler, float beta, int maxVertices, TransportMode mode,
                 bool specular, Subpath& path) {
    if (path.size >= maxVertices) return;
    SubpathDraws draws{sampler, mode};
    if (!ctx.scene.media().empty()) {
        if (specular) walk<true, true>(ctx, ray, draws, beta, maxVertices, mode, path);
        else walk<false, true>(ctx, ray, draws, beta, maxVertices, mode, path);
    } else if (specular) {
        walk<true, false>(ctx, ray, draws, beta, maxVertices, mode, path);
    } else {
        walk<false, false>(ctx, ray, draws, beta, maxVertices, mode, path);
    }
}

}  // namespace

void cameraSubpath(const RenderContext& ctx, float x, float y, Sampler& sampler, int maxVertices, bool specular, Subpath& out) {
    PathVertex& e = out.v[0];
    e = PathVertex{};
    e.type = PathVertex::Type::Camera;
    e.p = ctx.camera.position();
    e.ng = ctx.camera.forward();
    e.beta = 1;  // We cos / pdf = 1: importance and pdf share one normalisation
    e.pdfFwd = 1;
    out.size = 1;
    subpathWalk(ctx, ctx.camera.generateRay(x, y), sampler, 1.0f, maxVertices, TransportMode::Radiance, specular, out);
}

void lightSubpath(const RenderContext& ctx, Sampler& sampler, int maxVertices, bool specular, Subpath& out,
                  const EmissionDistribution* emission) {
    out.size = 0;
    const float uL = sampler.get1D(dims::kLightEmitChoice);
    const Vec2 uP = sampler.get2D(dims::kLightEmitPoint);
    const Vec2 uD = sampler.get2DPolar(dims::kLightEmitDirection);
    if (maxVertices < 1) return;
    const EmittedRay e = sampleEmittedRay(ctx.scene, emission, uL, uP, uD);
    const LightPoint& lp = e.lp;
    if (lp.pdfA <= 0) return;
    PathVertex& l = out.v[0];
    l = PathVertex{};
    l.type = PathVertex::Type::Light;
    l.p = lp.p;
    l.ng = lp.ng;
    l.beta = lp.Le / lp.pdfA;
    l.pdfFwd = lp.pdfA;
    l.prim = lp.prim;
    l.material = &ctx.scene.material(lp.prim);
    out.size = 1;
    if (e.cosTheta <= 0) return;  // vertex 1 would have density 0
    subpathWalk(ctx, spawnRay(lp.p, lp.ng, e.d), sampler, e.weight<float>(), maxVertices, TransportMode::Importance,
                specular, out);
}

float segmentT(const RenderContext& ctx, const PathVertex& a, const PathVertex& b) {
    return ctx.scene.media().empty() ? 1.0f : transmittanceApprox(ctx.scene.media(), a.p, b.p);
}

float pdfArea(const RenderContext& ctx, const PathVertex& v, const PathVertex* prev, const PathVertex& next,
              bool vIsLightEndpoint, float T) {
    if (next.type == PathVertex::Type::Camera) return 0;  // nothing hits a pinhole
    const Vec3 d = next.p - v.p;
    const float dist = length(d);
    if (!(dist > 0)) return 0;
    const Vec3 w = d / dist;
    float pdfW = 0;
    if (v.type == PathVertex::Type::Camera) {
        pdfW = ctx.camera.pdfW(w);
    } else if (v.type == PathVertex::Type::Light || vIsLightEndpoint) {
        pdfW = std::max(0.0f, dot(v.ng, w)) * kInvPi;  // cosine emission
    } else if (v.inMedium()) {
        pdfW = phaseEval(v.medium->g(), normalize(prev->p - v.p), w);  // sampled exactly: pdf = p
    } else {
        const Vec3 wo = normalize(prev->p - v.p);
        pdfW = v.material->isDelta() ? deltaLobeProb(*v.material, v.ng, wo, w) : bsdfPdf(*v.material, v.ng, wo, w);
    }
    // Area to solid angle: |cos| at a surface, the collision density sigma_t at a medium vertex.
    const float toNext = next.inMedium() ? next.sigmaT : std::fabs(dot(next.ng, w));
    const float pdf = pdfW * toNext / (dist * dist);
    if (ctx.scene.media().empty()) return pdf;
    return pdf * (T >= 0 ? T : transmittanceApprox(ctx.scene.media(), v.p, next.p));
}

float vertexScatter(const PathVertex& v, Vec3 w, TransportMode mode, bool isLightEndpoint) {
    if (isLightEndpoint) return dot(v.ng, w) > 0 ? 1.0f : 0.0f;  // Le is in beta: cosine emission's directional factor
    if (v.inMedium()) return phaseEval(v.medium->g(), v.wo, w);
    return bsdfEval(*v.material, v.ng, v.wo, w, mode);
}

void connectionDensities(const RenderContext& ctx, const Subpath& light, int s, const Subpath& camera, int t,
                         PathDensities& d) {
    const int n = s + t;
    d.n = n;
    d.pL0s1 = -1;
    for (int i = 0; i < s; ++i) {
        const PathVertex& q = light.v[i];
        d.pL[i] = q.pdfFwd, d.pC[i] = q.pdfRev, d.delta[i] = q.delta, d.medium[i] = q.inMedium();
    }
    for (int i = s; i < n; ++i) {
        const PathVertex& p = camera.v[n - 1 - i];
        d.pC[i] = p.pdfFwd, d.pL[i] = p.pdfRev, d.delta[i] = p.delta, d.medium[i] = p.inMedium();
    }
    d.pL[n - 1] = 0;  // the eye
    const PathVertex& pt = camera.v[t - 1];
    if (s == 0) {
        // The camera path's last vertex acts as the light endpoint.
        d.pL[0] = ctx.scene.lightPdfA(pt.prim);
        if (t >= 2) d.pL[1] = pdfArea(ctx, pt, nullptr, camera.v[t - 2], true, pt.Tprev);
        return;
    }
    const PathVertex& qs = light.v[s - 1];
    const float Tc = segmentT(ctx, qs, pt);  // the connection's; the other two segments' are stored
    d.pL[s] = pdfArea(ctx, qs, s >= 2 ? &light.v[s - 2] : nullptr, pt, false, Tc);
    d.pC[s - 1] = pdfArea(ctx, pt, t >= 2 ? &camera.v[t - 2] : nullptr, qs, false, Tc);
    if (t >= 2) d.pL[s + 1] = pdfArea(ctx, pt, &qs, camera.v[t - 2], false, pt.Tprev);
    if (s >= 2) d.pC[s - 2] = pdfArea(ctx, qs, &pt, light.v[s - 2], false, qs.Tprev);
}

void recomputeDensities(const RenderContext& ctx, const Subpath& light, int s, const Subpath& camera, int t,
                        PathDensities& d) {
    const int n = s + t;
    d.n = n;
    d.pL0s1 = -1;
    std::array<const PathVertex*, kMaxPathVertices> x{};
    for (int i = 0; i < n; ++i) x[i] = i < s ? &light.v[i] : &camera.v[n - 1 - i];
    for (int i = 0; i < n; ++i) {
        d.delta[i] = x[i]->type == PathVertex::Type::Surface && x[i]->material->isDelta();
        d.medium[i] = x[i]->inMedium();
    }
    d.pL[0] = ctx.scene.lightPdfA(x[0]->prim);
    for (int i = 1; i < n; ++i) d.pL[i] = pdfArea(ctx, *x[i - 1], i >= 2 ? x[i - 2] : nullptr, *x[i], i == 1);
    d.pC[n - 1] = 1;
    for (int i = n - 2; i >= 0; --i) d.pC[i] = pdfArea(ctx, *x[i + 1], i + 2 < n ? x[i + 2] : nullptr, *x[i]);
}

bool strategyValid(const PathDensities& d, int i) {
    return (i == 0 || !d.delta[i - 1]) && (i == d.n || !d.delta[i]);
}

float misWeight(const PathDensities& d, int s, float exponent, const float* scale) {
    // sum_i (p_i / p_s)^beta over valid strategies i, walking outward from s.
    auto pw = [exponent](float r) { return exponent == 1 ? r : r * r; };
    // r is p_i / p_s with pL[0] for every strategy; strategy 1 may sample
    // vertex 0 with pL0s1 instead, which scales p_1 by c1 = pL0s1 / pL[0].
    const double c1 = d.pL0s1 >= 0 && d.pL[0] > 0 ? double(d.pL0s1) / d.pL[0] : 1.0;
    // scale[] covers s = 0..n-1; the t = 0 strategy (never valid for a pinhole) keeps 1.
    const float scaleS = scale && s < d.n ? scale[s] : 1.0f;  // once per call, not per strategy
    auto ratio = [&](int i, double r) {
        const double q = i == 1 ? r * c1 : (s == 1 ? r / c1 : r);
        return scale ? q * (i < d.n ? scale[i] : 1.0f) / scaleS : q;
    };
    // A density that is not finite (coincident vertices: a free flight in a
    // medium shorter than float spacing, whose segment has no direction) gives
    // weight 0 to the strategies that meet it (weightFinite).
    double sum = 1, r = 1;
    for (int i = s + 1; i <= d.n; ++i) {
        r *= d.pC[i - 1] > 0 ? double(d.pL[i - 1]) / d.pC[i - 1] : 0.0;
        if (r == 0) break;  // every further strategy has density 0 too
        if (!(r < HUGE_VAL)) return 0.0f;
        if (strategyValid(d, i)) sum += pw(float(ratio(i, r)));
    }
    r = 1;
    for (int i = s - 1; i >= 0; --i) {
        r *= d.pL[i] > 0 ? double(d.pC[i]) / d.pL[i] : 0.0;
        if (r == 0) break;
        if (!(r < HUGE_VAL)) return 0.0f;
        if (strategyValid(d, i)) sum += pw(float(ratio(i, r)));
    }
    return weightFinite(float(1 / sum));
}

float connectContribution(const RenderContext& ctx, const Subpath& light, int s, const Subpath& camera, int t, Rng* rng) {
    const PathVertex& pt = camera.v[t - 1];
    if (s == 0) return pt.inMedium() ? 0.0f : pt.beta * emittedRadiance(*pt.material, pt.ng, pt.wo);
    const PathVertex& qs = light.v[s - 1];
    if (pt.delta || qs.delta) return 0;
    const Vec3 d = pt.p - qs.p;
    const float dist2 = lengthSquared(d);
    if (!(dist2 > 0)) return 0;
    const Vec3 w = d / std::sqrt(dist2);  // qs -> pt
    const float fq = vertexScatter(qs, w, TransportMode::Importance, s == 1);
    if (fq <= 0) return 0;
    const float fp = vertexScatter(pt, -w, TransportMode::Radiance, false);
    if (fp <= 0) return 0;
    const float G = vertexCos(qs, w) * vertexCos(pt, w) / dist2;
    float value = qs.beta * fq * G * fp * pt.beta;
    if (value <= 0) return 0;
    const Ray shadow = spawnRayTo(qs.p, qs.ng, pt.p, pt.ng);  // a medium vertex (ng = 0) is not offset
    if (ctx.scene.occluded(shadow)) return 0;
    if (!ctx.scene.media().empty()) value *= transmittanceRatio(ctx.scene.media(), shadow.o, shadow.d, shadow.tMax, *rng);
    return value;
}

void lightVertexFromSampler(const RenderContext& ctx, const LightPoint& lp, float emissionPdfA, Subpath& out) {
    PathVertex& l = out.v[0];
    l = PathVertex{};
    l.type = PathVertex::Type::Light;
    l.p = lp.p, l.ng = lp.ng, l.prim = lp.prim;
    l.beta = lp.Le / lp.pdfA;
    l.pdfFwd = emissionPdfA;
    l.pdfS1 = lp.pdfA;
    l.material = &ctx.scene.material(lp.prim);
    out.size = 1;
}

CameraSplat connectToCamera(const RenderContext& ctx, const Subpath& light, int s, Rng* rng) {
    const PathVertex& qs = light.v[s - 1];
    if (qs.delta) return {};
    const auto cc = ctx.camera.connect(qs.p);
    if (!cc) return {};
    const Vec3 w = cc->wi;  // toward the eye
    const float fq = vertexScatter(qs, w, TransportMode::Importance, s == 1);
    if (fq <= 0) return {};
    float value = qs.beta * fq * vertexCos(qs, w) / (cc->dist * cc->dist) * cc->We;
    if (!(value > 0)) return {};
    const Vec3 o = offsetRayOrigin(qs.p, qs.ng, w);
    const Ray shadow{o, ctx.camera.position() - o, 1.0f - 1e-4f};
    if (ctx.scene.occluded(shadow)) return {};
    if (!ctx.scene.media().empty()) {
        value *= transmittanceRatio(ctx.scene.media(), shadow.o, shadow.d, shadow.tMax, *rng);
        if (!(value > 0)) return {};
    }
    return {cc->rasterX, cc->rasterY, value};
}

}  // namespace tb
