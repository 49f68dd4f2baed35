// The scene core that integrators see: ray queries, materials, luminaires and
// the analysis of which effects the scene calls for. Embree stays behind this
// interface: only the two ray queries below call it, inline because they sit
// on every path's critical path (the Embree header is C and cheap to include).
// A brute-force intersector (intersectBruteForce) gives the same answers for tests.
#pragma once

#include <embree3/rtcore.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/util/math.h"
#include "core/scene/medium.h"
#include "core/sampling/sampling.h"
#include "core/input/scene_desc.h"
#include "core/util/stats.h"

namespace tb {

// What the scene calls for; integrators compile paths for what is present.
struct SceneFeatures {
    bool mirrors = false;
    bool dielectrics = false;
    bool spheres = false;
    bool media = false;  // 'v' boxes of participating medium (core/scene/medium.h)
    int luminaires = 0;
    bool specular() const { return mirrors || dielectrics; }
    bool multipleLights() const { return luminaires > 1; }
    std::string describe() const;
};

// Forcing an effect on lets benchmarks measure what skipping it saves.
struct ForcedEffects {
    bool specular = false;  // run the general material code on an all-diffuse scene
    bool media = false;     // run the media code (with no medium) on a scene without 'v'
};

struct SurfaceHit {
    Vec3 p;      // refined onto the surface
    Vec3 ng;     // front normal (not flipped toward the ray)
    float t = 0;
    int prim = -1;  // quads first, then spheres
    Frame frame;    // Frame(ng): precomputed per quad, so sampling need not build it
};

// A point on a luminaire. pdfA includes the probability of picking the luminaire.
struct LightPoint {
    Vec3 p, ng;
    float Le = 0;
    float pdfA = 0;
    int prim = -1;
};

struct Primitive {
    enum class Kind : uint8_t { Quad, Sphere } kind;
    Material material;
    Vec3 v[4];        // quad vertices, or v[0] = sphere centre
    float radius = 0;
    Vec3 n;           // quad front normal
    Frame frame;      // Frame(n) for quads
    float area = 0;
    float triArea0 = 0;  // area of triangle (v0, v1, v2); the other is (v0, v2, v3)
    bool parallelogram = false;  // v3 = v0 + (v2 - v1): sampled by a linear map
};

class Scene {
public:
    explicit Scene(const SceneDesc& desc);
    ~Scene();
    Scene(const Scene&) = delete;
    Scene& operator=(const Scene&) = delete;

    std::optional<SurfaceHit> intersect(const Ray& ray) const;
    bool occluded(const Ray& ray) const;  // anything in (0, ray.tMax)
    std::optional<SurfaceHit> intersectBruteForce(const Ray& ray) const;

    const Primitive& primitive(int i) const { return prims_[i]; }
    const Material& material(int i) const { return prims_[i].material; }
    int primitiveCount() const { return static_cast<int>(prims_.size()); }
    const SceneFeatures& features() const { return features_; }
    const std::string& path() const { return path_; }

    // Luminaires, chosen by power Le * pi * area (front face only).
    int lightCount() const { return static_cast<int>(lights_.size()); }
    LightPoint sampleLightPoint(float uLight, Vec2 u) const;
    float lightPdfA(int prim) const;  // pick probability / area, 0 if not a light
    float lightPickPmf(int prim) const;
    double totalLightPower() const { return lightPower_; }
    int lightPrim(int light) const { return lights_[light]; }   // light index -> primitive
    int lightIndex(int prim) const { return lightOfPrim_[prim]; }  // primitive -> light index or -1

    // The RTCScene, for benchmarks that time Embree alone (opaque here so that
    // Embree's headers stay out of the integrators).
    void* embreeHandle() const;

    // Participating media, one per 'v' line (empty: features().media is false).
    const std::vector<Medium>& media() const { return media_; }

    Vec3 boundsMin() const { return bmin_; }
    Vec3 boundsMax() const { return bmax_; }

private:
    struct EmbreeState;
    std::string path_;
    std::vector<Primitive> prims_;
    std::vector<int> lights_;            // light index -> primitive
    std::vector<int> lightOfPrim_;       // primitive -> light index or -1
    Distribution1D lightDistribution_;
    double lightPower_ = 0;
    SceneFeatures features_;
    Vec3 bmin_, bmax_;
    std::vector<Medium> media_;
    std::unique_ptr<EmbreeState> embree_;
    RTCScene rtc_ = nullptr;  // owned by embree_
    unsigned quadGeomID_ = RTC_INVALID_GEOMETRY_ID;
    int quadCount_ = 0;
};

inline std::optional<SurfaceHit> Scene::intersect(const Ray& ray) const {
    ++threadCounters().rays;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    rh.ray.org_x = ray.o.x, rh.ray.org_y = ray.o.y, rh.ray.org_z = ray.o.z;
    rh.ray.dir_x = ray.d.x, rh.ray.dir_y = ray.d.y, rh.ray.dir_z = ray.d.z;
    rh.ray.tnear = 0;
    rh.ray.tfar = ray.tMax;
    rh.ray.mask = ~0u;
    rh.ray.flags = 0;
    rh.ray.time = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(rtc_, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
    SurfaceHit h;
    h.t = rh.ray.tfar;
    Vec3 p = ray.o + ray.d * h.t;
    if (rh.hit.geomID == quadGeomID_) {
        h.prim = static_cast<int>(rh.hit.primID);
        const Primitive& q = prims_[h.prim];
        h.ng = q.n;
        h.frame = q.frame;
        // No projection back onto the plane: o + t d is within ~3 ulp of it,
        // which the ray offset (30 ulp) covers, and the projection would sit
        // on the critical path from one hit to the next ray.
    } else {
        h.prim = quadCount_ + static_cast<int>(rh.hit.primID);
        const Primitive& s = prims_[h.prim];
        h.ng = normalize(p - s.v[0]);
        h.frame = Frame(h.ng);
        p = s.v[0] + h.ng * s.radius;  // back onto the sphere
    }
    h.p = p;
    return h;
}

inline bool Scene::occluded(const Ray& ray) const {
    ++threadCounters().shadowRays;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay r;
    r.org_x = ray.o.x, r.org_y = ray.o.y, r.org_z = ray.o.z;
    r.dir_x = ray.d.x, r.dir_y = ray.d.y, r.dir_z = ray.d.z;
    r.tnear = 0;
    r.tfar = ray.tMax;
    r.mask = ~0u;
    r.flags = 0;
    r.time = 0;
    rtcOccluded1(rtc_, &ctx, &r);
    return r.tfar < 0;
}

// Uniform point on a primitive's surface, density 1 / area. Inline with
// sampleLightPoint: both run at every bounce of every integrator.
inline void samplePrimitiveArea(const Primitive& prim, Vec2 u, Vec3* p, Vec3* n) {
    if (prim.kind == Primitive::Kind::Sphere) {
        const Vec3 d = sampleUniformSphere(u);
        *p = prim.v[0] + d * prim.radius;
        *n = d;
        return;
    }
    if (prim.parallelogram) {  // uniform by a linear map: density 1 / area
        *p = prim.v[0] + (prim.v[1] - prim.v[0]) * u.x + (prim.v[3] - prim.v[0]) * u.y;
        *n = prim.n;
        return;
    }
    // Pick one of the two triangles by area, reusing u.x.
    const float f = prim.triArea0 / prim.area;
    if (u.x < f) {
        *p = sampleTriangle(prim.v[0], prim.v[1], prim.v[2], {u.x / f, u.y});
    } else {
        *p = sampleTriangle(prim.v[0], prim.v[2], prim.v[3], {std::min((u.x - f) / (1 - f), 0x1.fffffep-1f), u.y});
    }
    *n = prim.n;
}

inline LightPoint Scene::sampleLightPoint(float uLight, Vec2 u) const {
    LightPoint lp;
    if (lights_.empty()) return lp;
    float pmf = 1;
    const int li = lights_.size() == 1 ? 0 : lightDistribution_.sample(uLight, &pmf);
    const Primitive& prim = prims_[lights_[li]];
    samplePrimitiveArea(prim, u, &lp.p, &lp.ng);
    lp.Le = prim.material.Le;
    lp.pdfA = pmf / prim.area;
    lp.prim = lights_[li];
    return lp;
}


}  // namespace tb
