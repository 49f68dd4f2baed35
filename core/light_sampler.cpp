#include "light_sampler.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "params.h"

namespace tb {

LightSamplerKind parseLightSamplerKind(const std::string& value, const std::string& param) {
    if (value == "power") return LightSamplerKind::Power;
    if (value == "uniform") return LightSamplerKind::Uniform;
    if (value == "tree") return LightSamplerKind::Tree;
    throw ParamError("parameter '" + param + "': expected power, uniform or tree, got '" + value + "'");
}

const char* lightSamplerName(LightSamplerKind kind) {
    switch (kind) {
        case LightSamplerKind::Power: return "power";
        case LightSamplerKind::Uniform: return "uniform";
        case LightSamplerKind::Tree: return "tree";
    }
    return "?";
}

namespace {

float safeSqrt(float x) { return std::sqrt(std::max(0.0f, x)); }
float safeAcos(float x) { return std::acos(std::clamp(x, -1.0f, 1.0f)); }

// cos and sin of max(0, a - b) from those of a and b (pbrt-v4 cosSubClamped / sinSubClamped).
float cosSubClamped(float sinA, float cosA, float sinB, float cosB) {
    return cosA > cosB ? 1.0f : cosA * cosB + sinA * sinB;
}
float sinSubClamped(float sinA, float cosA, float sinB, float cosB) {
    return cosA > cosB ? 0.0f : sinA * cosB - cosA * sinB;
}

// Angle between unit vectors, stable near 0 and pi.
float angleBetween(Vec3 a, Vec3 b) {
    if (dot(a, b) < 0) return kPi - 2 * std::asin(std::min(1.0f, length(a + b) / 2));
    return 2 * std::asin(std::min(1.0f, length(b - a) / 2));
}

}  // namespace

LightBounds lightBounds(const Primitive& prim) {
    LightBounds b;
    b.phi = prim.material.Le * kPi * prim.area;  // Phi = Le pi A, as Scene's power distribution
    b.cosThetaE = 0;                             // Lambertian: emits up to pi / 2 from the normal
    if (prim.kind == Primitive::Kind::Sphere) {
        const Vec3 r{prim.radius, prim.radius, prim.radius};
        b.bmin = prim.v[0] - r, b.bmax = prim.v[0] + r;
        b.cosThetaO = -1;  // normals in every direction
        return b;
    }
    for (const Vec3& v : prim.v) {
        b.bmin = {std::min(b.bmin.x, v.x), std::min(b.bmin.y, v.y), std::min(b.bmin.z, v.z)};
        b.bmax = {std::max(b.bmax.x, v.x), std::max(b.bmax.y, v.y), std::max(b.bmax.z, v.z)};
    }
    b.w = prim.n;
    b.cosThetaO = 1;  // one planar quad: one normal
    return b;
}

LightBounds unionBounds(const LightBounds& a, const LightBounds& b) {
    if (a.phi == 0) return b;
    if (b.phi == 0) return a;
    LightBounds u;
    u.bmin = {std::min(a.bmin.x, b.bmin.x), std::min(a.bmin.y, b.bmin.y), std::min(a.bmin.z, b.bmin.z)};
    u.bmax = {std::max(a.bmax.x, b.bmax.x), std::max(a.bmax.y, b.bmax.y), std::max(a.bmax.z, b.bmax.z)};
    u.phi = a.phi + b.phi;
    u.cosThetaE = std::min(a.cosThetaE, b.cosThetaE);
    // Cone union (pbrt-v4 DirectionCone Union): the smallest cone holding both.
    const float thetaA = safeAcos(a.cosThetaO), thetaB = safeAcos(b.cosThetaO);
    const float thetaD = angleBetween(a.w, b.w);
    if (std::min(thetaD + thetaB, kPi) <= thetaA) {
        u.w = a.w, u.cosThetaO = a.cosThetaO;
    } else if (std::min(thetaD + thetaA, kPi) <= thetaB) {
        u.w = b.w, u.cosThetaO = b.cosThetaO;
    } else {
        const float thetaO = (thetaA + thetaD + thetaB) / 2;
        const Vec3 axis = cross(a.w, b.w);
        if (thetaO >= kPi || lengthSquared(axis) == 0) {
            u.w = a.w, u.cosThetaO = -1;
        } else {
            // Rotate a.w toward b.w by thetaO - thetaA about their common normal (Rodrigues; axis is normal to a.w).
            const Vec3 k = normalize(axis);
            const float th = thetaO - thetaA;
            u.w = normalize(a.w * std::cos(th) + cross(k, a.w) * std::sin(th));
            // Float rounding must not make the cone tighter than its members: widen by 1e-4 rad.
            u.cosThetaO = std::cos(std::min(kPi, thetaO + 1e-4f));
        }
    }
    return u;
}

LightSampler::NodeBounds LightSampler::NodeBounds::from(const LightBounds& b) {
    NodeBounds nb;
    nb.pc = (b.bmin + b.bmax) * 0.5f;
    const Vec3 diag = b.bmax - b.bmin;
    nb.r = length(diag) / 2;
    nb.d2min = length(diag) / 2;
    nb.w = b.w;
    nb.phi = b.phi;
    nb.cosThetaO = b.cosThetaO;
    nb.sinThetaO = safeSqrt(1 - b.cosThetaO * b.cosThetaO);
    nb.cosThetaE = b.cosThetaE;
    return nb;
}

LightSampler::Importance LightSampler::NodeBounds::importanceRatio(Vec3 p, Vec3 n) const {
    // pbrt-v4 LightBounds::Importance: Phi cos(theta') / d^2, with theta' the
    // smallest angle between the emission cone and the direction to p that
    // the box allows, times the bound on the receiver's cosine. Square roots
    // are taken only where a clamp does not settle the cosine first.
    const Vec3 d = p - pc;
    const float dc2 = lengthSquared(d);
    const float d2 = std::max(dc2, d2min);  // as pbrt-v4 (max(d^2, |diag| / 2)): no blow-up near the box
    // Inside the bounding sphere every direction is possible: theta' = 0 and
    // the receiver's bound is 1 (the general formulas give exactly this).
    if (dc2 < r * r) return {phi, d2};
    const float invDist = 1 / std::sqrt(dc2);
    const Vec3 wi = d * invDist;
    // Directions from p subtended by the box's bounding sphere (pbrt-v4 BoundSubtendedDirections).
    const float sinThetaB = std::min(1.0f, r * invDist), cosThetaB = safeSqrt(1 - sinThetaB * sinThetaB);
    const float cosThetaW = dot(w, wi);
    float cosThetaP = 1;  // cos theta' = cos max(0, theta_w - theta_o - theta_b)
    if (cosThetaW <= cosThetaO) {
        const float sinThetaW = safeSqrt(1 - cosThetaW * cosThetaW);
        const float cosThetaX = cosSubClamped(sinThetaW, cosThetaW, sinThetaO, cosThetaO);
        const float sinThetaX = sinSubClamped(sinThetaW, cosThetaW, sinThetaO, cosThetaO);
        cosThetaP = cosSubClamped(sinThetaX, cosThetaX, sinThetaB, cosThetaB);
        if (cosThetaP <= cosThetaE) return {0, d2};
    }
    float num = phi * cosThetaP;
    if (n.x != 0 || n.y != 0 || n.z != 0) {
        // Two-sided receivers: |cos theta_i| bounded over the box.
        const float cosThetaI = std::fabs(dot(wi, n));
        if (cosThetaI <= cosThetaB) {
            const float sinThetaI = safeSqrt(1 - cosThetaI * cosThetaI);
            num *= cosThetaI * cosThetaB + sinThetaI * sinThetaB;
        }
    }
    return {std::max(num, 0.0f), d2};
}

// Probability of the first child: I0 / (I0 + I1) with I = num / d2, as
// num0 d2_1 / (num0 d2_1 + num1 d2_0); negative if both are 0. sample() and
// pmf() both call this, so they agree to the bit.
inline float LightSampler::firstChildProb(int node, Vec3 p, Vec3 n) const {
    const Importance a = nodes_[node + 1].bounds.importanceRatio(p, n);
    const Importance b = nodes_[nodes_[node].index].bounds.importanceRatio(p, n);
    const float x = a.num * b.d2, y = b.num * a.d2;
    return x + y > 0 ? x / (x + y) : -1.0f;
}

float lightImportance(const LightBounds& b, Vec3 p, Vec3 n) {
    const auto i = LightSampler::NodeBounds::from(b).importanceRatio(p, n);
    return i.num / i.d2;
}

LightSampler::LightSampler(const Scene& scene, LightSamplerKind kind)
    : scene_(scene), kind_(scene.lightCount() > 1 ? kind : LightSamplerKind::Power) {
    if (kind_ != LightSamplerKind::Tree) return;
    const auto t0 = std::chrono::steady_clock::now();
    const int n = scene.lightCount();
    std::vector<LightBounds> lb(n);
    std::vector<int> order(n);
    for (int i = 0; i < n; ++i) lb[i] = lightBounds(scene.primitive(scene.lightPrim(i))), order[i] = i;
    trail_.assign(n, 0);
    nodes_.reserve(2 * n);
    build(order, 0, n, lb, 0, 0);
    buildSeconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Median split of the centroids along their longest axis: light counts halve
// at every level, so depth is ceil(log2 N) + 1.
int LightSampler::build(std::vector<int>& lights, int begin, int end, const std::vector<LightBounds>& lb,
                        uint64_t trail, int depth) {
    const int self = static_cast<int>(nodes_.size());
    nodes_.push_back({});
    depth_ = std::max(depth_, depth + 1);
    if (end - begin == 1) {
        const int li = lights[begin];
        nodes_[self].bounds = NodeBounds::from(lb[li]);
        nodes_[self].index = li;
        nodes_[self].leaf = true;
        trail_[li] = trail;
        return self;
    }
    Vec3 cmin{INFINITY, INFINITY, INFINITY}, cmax{-INFINITY, -INFINITY, -INFINITY};
    auto centroid = [&](int li) { return (lb[li].bmin + lb[li].bmax) * 0.5f; };
    for (int i = begin; i < end; ++i) {
        const Vec3 c = centroid(lights[i]);
        cmin = {std::min(cmin.x, c.x), std::min(cmin.y, c.y), std::min(cmin.z, c.z)};
        cmax = {std::max(cmax.x, c.x), std::max(cmax.y, c.y), std::max(cmax.z, c.z)};
    }
    const Vec3 ext = cmax - cmin;
    const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
    auto key = [&](int li) { const Vec3 c = centroid(li); return axis == 0 ? c.x : (axis == 1 ? c.y : c.z); };
    std::sort(lights.begin() + begin, lights.begin() + end, [&](int a, int b) {
        const float ka = key(a), kb = key(b);
        return ka < kb || (ka == kb && a < b);
    });
    const int mid = begin + (end - begin) / 2;
    build(lights, begin, mid, lb, trail, depth + 1);
    const int second = build(lights, mid, end, lb, trail | (uint64_t(1) << depth), depth + 1);
    LightBounds u;
    for (int i = begin; i < end; ++i) u = unionBounds(u, lb[lights[i]]);
    nodes_[self].index = second;
    nodes_[self].bounds = NodeBounds::from(u);
    return self;
}

LightChoice LightSampler::sample(Vec3 p, Vec3 n, float u) const {
    const int count = scene_.lightCount();
    if (count == 0) return {};
    if (kind_ == LightSamplerKind::Power) {
        // Same choice as Scene::sampleLightPoint.
        float pmf = 1;
        const int li = count == 1 ? 0 : scene_.lightIndex(scene_.sampleLightPoint(u, {0.5f, 0.5f}).prim);
        pmf = scene_.lightPickPmf(scene_.lightPrim(li));
        return {li, pmf};
    }
    if (kind_ == LightSamplerKind::Uniform) {
        const int li = std::min(static_cast<int>(u * float(count)), count - 1);
        return {li, 1.0f / float(count)};
    }
    int node = 0;
    float pmf = 1;
    for (;;) {
        const Node& nd = nodes_[node];
        if (nd.leaf) return {nd.index, pmf};
        const float p0 = firstChildProb(node, p, n);
        if (p0 < 0) return {};
        if (u < p0) {
            u = std::min(u / p0, 0x1.fffffep-1f);
            pmf *= p0;
            node = node + 1;
        } else {
            u = std::min((u - p0) / (1 - p0), 0x1.fffffep-1f);
            pmf *= 1 - p0;
            node = nd.index;
        }
    }
}

float LightSampler::pmf(Vec3 p, Vec3 n, int light) const {
    const int count = scene_.lightCount();
    if (light < 0 || light >= count) return 0;
    if (kind_ == LightSamplerKind::Power) return scene_.lightPickPmf(scene_.lightPrim(light));
    if (kind_ == LightSamplerKind::Uniform) return 1.0f / float(count);
    const uint64_t trail = trail_[light];
    int node = 0, depth = 0;
    float pmf = 1;
    while (!nodes_[node].leaf) {
        const Node& nd = nodes_[node];
        const float p0 = firstChildProb(node, p, n);
        if (p0 < 0) return 0;
        if ((trail >> depth) & 1) pmf *= 1 - p0, node = nd.index;
        else pmf *= p0, node = node + 1;
        ++depth;
    }
    return pmf;
}

LightPoint LightSampler::sampleLightPointAt(Vec3 p, Vec3 n, float uLight, Vec2 u) const {
    LightPoint lp;
    const LightChoice c = sample(p, n, uLight);
    if (c.light < 0 || !(c.pmf > 0)) return lp;
    const int prim = scene_.lightPrim(c.light);
    const Primitive& pr = scene_.primitive(prim);
    samplePrimitiveArea(pr, u, &lp.p, &lp.ng);
    lp.Le = pr.material.Le;
    lp.pdfA = c.pmf / pr.area;
    lp.prim = prim;
    return lp;
}

uint64_t LightSampler::memoryBytes() const {
    return sizeof(*this) + nodes_.capacity() * sizeof(Node) + trail_.capacity() * sizeof(uint64_t);
}

}  // namespace tb
