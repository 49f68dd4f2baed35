#include "core/lights/light_sampler.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "core/lights/light_cache.h"
#include "core/render/params.h"

namespace tb {

LightSamplerKind parseLightSamplerKind(const std::string& value, const std::string& param) {
    if (value == "power") return LightSamplerKind::Power;
    if (value == "uniform") return LightSamplerKind::Uniform;
    if (value == "tree") return LightSamplerKind::Tree;
    if (value == "spatial") return LightSamplerKind::Spatial;
    throw ParamError("parameter '" + param + "': expected power, uniform, tree or spatial, got '" + value + "'");
}

ParamSpec lightSamplerParam() {
    return {"light_sampler", "spatial",
            "luminaire choice for light sampling: spatial (per-cell cache of the lights' importance and visibility), "
            "tree (light BVH), power or uniform"};
}

LightSamplerKind lightSamplerFrom(const ParamMap& params) {
    return parseLightSamplerKind(params.getString("light_sampler"), "light_sampler");
}

const char* lightSamplerName(LightSamplerKind kind) {
    switch (kind) {
        case LightSamplerKind::Power: return "power";
        case LightSamplerKind::Uniform: return "uniform";
        case LightSamplerKind::Tree: return "tree";
        case LightSamplerKind::Spatial: return "spatial";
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

// Four floats in one SSE register where there is one (x86-64 always), else
// four scalars: the same IEEE operations lane by lane either way.
#if defined(__SSE2__)
struct F4 {
    __m128 v;
    static F4 load(const float* a) { return {_mm_load_ps(a)}; }
    static F4 all(float x) { return {_mm_set1_ps(x)}; }
    void store(float* a) const { _mm_storeu_ps(a, v); }
};
inline F4 operator+(F4 a, F4 b) { return {_mm_add_ps(a.v, b.v)}; }
inline F4 operator-(F4 a, F4 b) { return {_mm_sub_ps(a.v, b.v)}; }
inline F4 operator*(F4 a, F4 b) { return {_mm_mul_ps(a.v, b.v)}; }
inline F4 operator/(F4 a, F4 b) { return {_mm_div_ps(a.v, b.v)}; }
inline F4 min(F4 a, F4 b) { return {_mm_min_ps(a.v, b.v)}; }
inline F4 max(F4 a, F4 b) { return {_mm_max_ps(a.v, b.v)}; }
inline F4 sqrt(F4 a) { return {_mm_sqrt_ps(a.v)}; }
inline F4 abs(F4 a) { return {_mm_andnot_ps(_mm_set1_ps(-0.0f), a.v)}; }
struct M4 {
    __m128 v;
};
inline M4 operator<(F4 a, F4 b) { return {_mm_cmplt_ps(a.v, b.v)}; }
inline M4 operator<=(F4 a, F4 b) { return {_mm_cmple_ps(a.v, b.v)}; }
inline M4 operator&(M4 a, M4 b) { return {_mm_and_ps(a.v, b.v)}; }
inline M4 andNot(M4 a, M4 b) { return {_mm_andnot_ps(b.v, a.v)}; }  // a and not b
inline F4 select(M4 m, F4 a, F4 b) { return {_mm_or_ps(_mm_and_ps(m.v, a.v), _mm_andnot_ps(m.v, b.v))}; }
inline M4 allMask(bool b) { return {_mm_castsi128_ps(_mm_set1_epi32(b ? -1 : 0))}; }
#else
struct F4 {
    float v[4];
    static F4 load(const float* a) { return {{a[0], a[1], a[2], a[3]}}; }
    static F4 all(float x) { return {{x, x, x, x}}; }
    void store(float* a) const { for (int i = 0; i < 4; ++i) a[i] = v[i]; }
};
struct M4 {
    bool v[4];
};
template <class Op>
inline F4 map(F4 a, F4 b, Op op) { return {{op(a.v[0], b.v[0]), op(a.v[1], b.v[1]), op(a.v[2], b.v[2]), op(a.v[3], b.v[3])}}; }
template <class Op>
inline M4 cmp(F4 a, F4 b, Op op) { return {{op(a.v[0], b.v[0]), op(a.v[1], b.v[1]), op(a.v[2], b.v[2]), op(a.v[3], b.v[3])}}; }
inline F4 operator+(F4 a, F4 b) { return map(a, b, [](float x, float y) { return x + y; }); }
inline F4 operator-(F4 a, F4 b) { return map(a, b, [](float x, float y) { return x - y; }); }
inline F4 operator*(F4 a, F4 b) { return map(a, b, [](float x, float y) { return x * y; }); }
inline F4 operator/(F4 a, F4 b) { return map(a, b, [](float x, float y) { return x / y; }); }
inline F4 min(F4 a, F4 b) { return map(a, b, [](float x, float y) { return y < x ? y : x; }); }
inline F4 max(F4 a, F4 b) { return map(a, b, [](float x, float y) { return y > x ? y : x; }); }
inline F4 sqrt(F4 a) { return map(a, a, [](float x, float) { return std::sqrt(x); }); }
inline F4 abs(F4 a) { return map(a, a, [](float x, float) { return std::fabs(x); }); }
inline M4 operator<(F4 a, F4 b) { return cmp(a, b, [](float x, float y) { return x < y; }); }
inline M4 operator<=(F4 a, F4 b) { return cmp(a, b, [](float x, float y) { return x <= y; }); }
inline M4 operator&(M4 a, M4 b) { return {{a.v[0] && b.v[0], a.v[1] && b.v[1], a.v[2] && b.v[2], a.v[3] && b.v[3]}}; }
inline M4 andNot(M4 a, M4 b) { return {{a.v[0] && !b.v[0], a.v[1] && !b.v[1], a.v[2] && !b.v[2], a.v[3] && !b.v[3]}}; }
inline F4 select(M4 m, F4 a, F4 b) {
    return {{m.v[0] ? a.v[0] : b.v[0], m.v[1] ? a.v[1] : b.v[1], m.v[2] ? a.v[2] : b.v[2], m.v[3] ? a.v[3] : b.v[3]}};
}
inline M4 allMask(bool b) { return {{b, b, b, b}}; }
#endif

// LightBounds::Importance (as NodeBounds::importanceRatio) for four lanes at
// once, every angle kept as the pair (D cos, D sin) with D = |p - pc|, so that
// no arc cosine or 1 / D is needed (one division, by |d|^2, at the end) and
// the square roots are independent of one another:
//   theta_w  between the cone axis and p:        (w . d, |d|^2 - (w . d)^2)^(1/2)
//   theta_b  half-angle of the bounding sphere:  ((|d|^2 - r^2)^(1/2), r)
//   theta_x = max(0, theta_w - theta_o), theta' = max(0, theta_x - theta_b),
//            cos(a - b) = cos a cos b + sin a sin b, and the clamp where cos a > cos b;
//   receiver |cos theta_i| from |n . d|, bounded by cos max(0, theta_i - theta_b).
// num = phi cos theta' cos theta_i' (times D^2 D^2 / |d|^4 = 1), d2 = max(|d|^2, d2min).
inline void importance4(const LightSampler::Block& b, int o, Vec3 p, Vec3 n, M4 hasN, float* num, float* d2) {
    const F4 dx = F4::all(p.x) - F4::load(b.pcx + o), dy = F4::all(p.y) - F4::load(b.pcy + o),
             dz = F4::all(p.z) - F4::load(b.pcz + o);
    const F4 dc2 = dx * dx + dy * dy + dz * dz;
    const F4 r = F4::load(b.r + o), zero = F4::all(0);
    const F4 dist = sqrt(dc2);
    const F4 cW = F4::load(b.wx + o) * dx + F4::load(b.wy + o) * dy + F4::load(b.wz + o) * dz;
    const F4 sW = sqrt(max(zero, dc2 - cW * cW));
    const F4 cB = sqrt(max(zero, dc2 - r * r));  // sB = r outside the sphere
    const F4 cosO = F4::load(b.cosThetaO + o), sinO = F4::load(b.sinThetaO + o);
    const M4 clampX = cosO * dist < cW;  // cos theta_w > cos theta_o: theta_x = 0
    const F4 cX = select(clampX, dist, cW * cosO + sW * sinO);
    const F4 sX = select(clampX, zero, sW * cosO - cW * sinO);
    const M4 clampP = cB < cX;  // theta_x < theta_b: theta' = 0
    const F4 cP = select(clampP, dc2, cX * cB + sX * r);  // D^2 cos theta'
    const M4 behind = andNot(cP <= F4::load(b.cosThetaE + o) * dc2, clampX);
    const F4 nd = F4::all(n.x) * dx + F4::all(n.y) * dy + F4::all(n.z) * dz;
    const F4 cI = abs(nd), sI = sqrt(max(zero, dc2 - cI * cI));
    const F4 cR = select(hasN & (cI <= cB), cI * cB + sI * r, dc2);  // D^2 cos theta_i'
    const F4 phi = F4::load(b.phi + o);
    const F4 inv = F4::all(1) / max(dc2, F4::all(1e-30f));
    const F4 outside = max(zero, phi * (cP * inv) * (cR * inv));
    const M4 inside = dc2 < r * r;  // every direction possible: theta' = 0, receiver bound 1
    select(inside, phi, select(behind, zero, outside)).store(num);
    max(dc2, F4::load(b.d2min + o)).store(d2);
}

// Probability of the first of two nodes: I0 / (I0 + I1) with I = num / d2,
// as num0 d2_1 / (num0 d2_1 + num1 d2_0); negative if both are 0.
inline float firstProb(const float* num, const float* d2, int a) {
    const float x = num[a] * d2[a + 1], y = num[a + 1] * d2[a];
    return x + y > 0 ? x / (x + y) : -1.0f;
}

// Descend into the first node with probability p0: rescale u to [0, 1) for the next choice.
inline bool takeFirst(float& u, float p0, float& pmf) {
    if (u < p0) {
        u = std::min(u / p0, 0x1.fffffep-1f);
        pmf *= p0;
        return true;
    }
    u = std::min((u - p0) / (1 - p0), 0x1.fffffep-1f);
    pmf *= 1 - p0;
    return false;
}

}  // namespace

void LightSampler::importanceBlock(const Block& b, Vec3 p, Vec3 n, float num[Block::kLanes], float d2[Block::kLanes]) {
    const M4 hasN = allMask(n.x != 0 || n.y != 0 || n.z != 0);
    importance4(b, 0, p, n, hasN, num, d2);
    importance4(b, 4, p, n, hasN, num + 4, d2 + 4);
}

void LightSampler::Block::set(int lane, const NodeBounds& nb) {
    pcx[lane] = nb.pc.x, pcy[lane] = nb.pc.y, pcz[lane] = nb.pc.z;
    wx[lane] = nb.w.x, wy[lane] = nb.w.y, wz[lane] = nb.w.z;
    r[lane] = nb.r, d2min[lane] = nb.d2min, phi[lane] = nb.phi;
    cosThetaO[lane] = nb.cosThetaO, sinThetaO[lane] = nb.sinThetaO, cosThetaE[lane] = nb.cosThetaE;
}

LightSampler::Block LightSampler::Block::empty() {
    Block b;
    NodeBounds none;
    none.phi = 0, none.d2min = 1;
    for (int lane = 0; lane < kLanes; ++lane) b.set(lane, none);
    return b;
}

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

float lightImportance(const LightBounds& b, Vec3 p, Vec3 n) {
    const auto i = LightSampler::NodeBounds::from(b).importanceRatio(p, n);
    return i.num / i.d2;
}

LightSampler::LightSampler(const Scene& scene, LightSamplerKind kind)
    : scene_(scene), kind_(scene.lightCount() > 1 ? kind : LightSamplerKind::Power) {
    const auto t0 = std::chrono::steady_clock::now();
    if (kind_ == LightSamplerKind::Spatial && scene.lightCount() > SpatialLightCache::kMaxLights) kind_ = LightSamplerKind::Tree;
    if (kind_ == LightSamplerKind::Spatial) {
        cache_ = std::make_unique<SpatialLightCache>(scene);
        buildSeconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return;
    }
    if (kind_ != LightSamplerKind::Tree) return;
    const int n = scene.lightCount();
    std::vector<LightBounds> lb(n);
    std::vector<int> order(n);
    for (int i = 0; i < n; ++i) lb[i] = lightBounds(scene.primitive(scene.lightPrim(i))), order[i] = i;
    trail_.assign(n, 0);
    std::vector<Node> nodes;
    nodes.reserve(2 * n);
    build(nodes, order, 0, n, lb, 0, 0);
    nodeCount_ = static_cast<int>(nodes.size());
    blocks_.reserve(nodes.size() / 2 + 1);
    buildBlock(nodes, 0);
    blocks_.shrink_to_fit();
    buildSeconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

LightSampler::~LightSampler() = default;

std::string LightSampler::effect() const {
    return scene_.lightCount() > 1 ? std::string(" light-sampler(") + lightSamplerName(kind_) + ")" : std::string();
}

// Median split of the centroids along their longest axis: light counts halve
// at every level, so depth is ceil(log2 N) + 1.
int LightSampler::build(std::vector<Node>& nodes, std::vector<int>& lights, int begin, int end,
                        const std::vector<LightBounds>& lb, uint64_t trail, int depth) {
    const int self = static_cast<int>(nodes.size());
    nodes.push_back({});
    depth_ = std::max(depth_, depth + 1);
    if (end - begin == 1) {
        const int li = lights[begin];
        nodes[self].bounds = NodeBounds::from(lb[li]);
        nodes[self].index = li;
        nodes[self].leaf = true;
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
    build(nodes, lights, begin, mid, lb, trail, depth + 1);
    const int second = build(nodes, lights, mid, end, lb, trail | (uint64_t(1) << depth), depth + 1);
    LightBounds u;
    for (int i = begin; i < end; ++i) u = unionBounds(u, lb[lights[i]]);
    nodes[self].index = second;
    nodes[self].bounds = NodeBounds::from(u);
    return self;
}

// The block of interior node `node`: its children in lanes 0, 1, theirs in 2-5.
int LightSampler::buildBlock(const std::vector<Node>& nodes, int node) {
    const int self = static_cast<int>(blocks_.size());
    blocks_.emplace_back();
    blocks_[self] = Block::empty();
    const int child[2] = {node + 1, nodes[node].index};
    int next[6] = {0, 0, 0, 0, 0, 0};
    for (int k = 0; k < 2; ++k) {
        const Node& c = nodes[child[k]];
        blocks_[self].set(k, c.bounds);
        if (c.leaf) {
            next[k] = -1 - c.index;
            continue;
        }
        const int grand[2] = {child[k] + 1, c.index};
        for (int g = 0; g < 2; ++g) {
            const Node& gc = nodes[grand[g]];
            const int lane = 2 + 2 * k + g;
            blocks_[self].set(lane, gc.bounds);
            next[lane] = gc.leaf ? -1 - gc.index : buildBlock(nodes, grand[g]);
        }
    }
    std::copy(next, next + 6, blocks_[self].next);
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
    if (kind_ == LightSamplerKind::Spatial) return cache_->sample(p, u);
    const M4 hasN = allMask(n.x != 0 || n.y != 0 || n.z != 0);
    alignas(16) float num[Block::kLanes], d2[Block::kLanes];
    float pmf = 1;
    for (int bi = 0;;) {
        const Block& b = blocks_[bi];
        importance4(b, 0, p, n, hasN, num, d2);
        if (b.next[1] >= 0) importance4(b, 4, p, n, hasN, num + 4, d2 + 4);  // B's children, if B is a node
        float p0 = firstProb(num, d2, 0);
        if (p0 < 0) return {};
        const int k = takeFirst(u, p0, pmf) ? 0 : 1;
        if (b.next[k] < 0) return {-1 - b.next[k], pmf};
        p0 = firstProb(num, d2, 2 + 2 * k);
        if (p0 < 0) return {};
        const int lane = 2 + 2 * k + (takeFirst(u, p0, pmf) ? 0 : 1);
        if (b.next[lane] < 0) return {-1 - b.next[lane], pmf};
        bi = b.next[lane];
    }
}

float LightSampler::pmf(Vec3 p, Vec3 n, int light) const {
    const int count = scene_.lightCount();
    if (light < 0 || light >= count) return 0;
    if (kind_ == LightSamplerKind::Power) return scene_.lightPickPmf(scene_.lightPrim(light));
    if (kind_ == LightSamplerKind::Uniform) return 1.0f / float(count);
    if (kind_ == LightSamplerKind::Spatial) return cache_->pmf(p, light);
    const uint64_t trail = trail_[light];
    const M4 hasN = allMask(n.x != 0 || n.y != 0 || n.z != 0);
    alignas(16) float num[Block::kLanes], d2[Block::kLanes];
    float pmf = 1;
    for (int bi = 0, depth = 0;; depth += 2) {
        const Block& b = blocks_[bi];
        const int k = int((trail >> depth) & 1);
        importance4(b, 0, p, n, hasN, num, d2);
        if (k == 1 && b.next[1] >= 0) importance4(b, 4, p, n, hasN, num + 4, d2 + 4);  // only the lanes on the path
        float p0 = firstProb(num, d2, 0);
        if (p0 < 0) return 0;
        pmf *= k ? 1 - p0 : p0;
        if (b.next[k] < 0) return pmf;
        p0 = firstProb(num, d2, 2 + 2 * k);
        if (p0 < 0) return 0;
        const int g = int((trail >> (depth + 1)) & 1);
        pmf *= g ? 1 - p0 : p0;
        const int lane = 2 + 2 * k + g;
        if (b.next[lane] < 0) return pmf;
        bi = b.next[lane];
    }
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
    return sizeof(*this) + blocks_.capacity() * sizeof(Block) + trail_.capacity() * sizeof(uint64_t) +
           (cache_ ? cache_->memoryBytes() : 0);
}

}  // namespace tb
