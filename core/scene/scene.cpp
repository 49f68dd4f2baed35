#include "core/scene/scene.h"

#include <cstdlib>

#include <embree3/rtcore.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "core/util/stats.h"

namespace tb {

std::string SceneFeatures::describe() const {
    std::ostringstream s;
    s << "luminaires=" << luminaires << " mirrors=" << (mirrors ? "yes" : "no")
      << " dielectrics=" << (dielectrics ? "yes" : "no") << " spheres=" << (spheres ? "yes" : "no")
      << " media=" << (media ? "yes" : "no");
    return s.str();
}

namespace {

struct SphereGeom {
    Vec3 c;
    float r;
};

// Ray-sphere in double precision: the glass sphere of scene5 touches the floor,
// so hits near grazing must not flip between the two roots.
bool intersectSphere(const SphereGeom& s, Vec3 o, Vec3 d, double tMin, double tMax, double* tHit) {
    const double ox = double(o.x) - s.c.x, oy = double(o.y) - s.c.y, oz = double(o.z) - s.c.z;
    const double dx = d.x, dy = d.y, dz = d.z;
    const double a = dx * dx + dy * dy + dz * dz;
    const double b = ox * dx + oy * dy + oz * dz;
    // Discriminant as r^2 - |o - (b/a) d|^2 avoids cancellation (Haines et al. 2019).
    const double k = b / a;
    const double lx = ox - k * dx, ly = oy - k * dy, lz = oz - k * dz;
    const double r2 = double(s.r) * s.r;
    const double disc = a * (r2 - (lx * lx + ly * ly + lz * lz));
    if (disc < 0) return false;
    const double c = ox * ox + oy * oy + oz * oz - r2;
    const double q = -b - std::copysign(std::sqrt(disc), b);
    double t0 = c / q, t1 = q / a;
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > tMin && t0 < tMax) return *tHit = t0, true;
    if (t1 > tMin && t1 < tMax) return *tHit = t1, true;
    return false;
}

void sphereBounds(const RTCBoundsFunctionArguments* args) {
    const auto* s = static_cast<const SphereGeom*>(args->geometryUserPtr) + args->primID;
    RTCBounds* b = args->bounds_o;
    const float pad = 1e-5f * (s->r + maxAbsComponent(s->c));
    b->lower_x = s->c.x - s->r - pad, b->lower_y = s->c.y - s->r - pad, b->lower_z = s->c.z - s->r - pad;
    b->upper_x = s->c.x + s->r + pad, b->upper_y = s->c.y + s->r + pad, b->upper_z = s->c.z + s->r + pad;
}

void sphereIntersect(const RTCIntersectFunctionNArguments* args) {
    if (args->N != 1 || !args->valid[0]) return;
    auto* rh = reinterpret_cast<RTCRayHit*>(args->rayhit);
    const auto& s = static_cast<const SphereGeom*>(args->geometryUserPtr)[args->primID];
    double t;
    if (!intersectSphere(s, {rh->ray.org_x, rh->ray.org_y, rh->ray.org_z}, {rh->ray.dir_x, rh->ray.dir_y, rh->ray.dir_z},
                         rh->ray.tnear, rh->ray.tfar, &t))
        return;
    rh->ray.tfar = static_cast<float>(t);
    rh->hit.u = rh->hit.v = 0;
    rh->hit.Ng_x = rh->ray.org_x + float(t) * rh->ray.dir_x - s.c.x;
    rh->hit.Ng_y = rh->ray.org_y + float(t) * rh->ray.dir_y - s.c.y;
    rh->hit.Ng_z = rh->ray.org_z + float(t) * rh->ray.dir_z - s.c.z;
    rh->hit.primID = args->primID;
    rh->hit.geomID = args->geomID;
    rh->hit.instID[0] = args->context->instID[0];
}

void sphereOccluded(const RTCOccludedFunctionNArguments* args) {
    if (args->N != 1 || !args->valid[0]) return;
    auto* ray = reinterpret_cast<RTCRay*>(args->ray);
    const auto& s = static_cast<const SphereGeom*>(args->geometryUserPtr)[args->primID];
    double t;
    if (intersectSphere(s, {ray->org_x, ray->org_y, ray->org_z}, {ray->dir_x, ray->dir_y, ray->dir_z}, ray->tnear,
                        ray->tfar, &t))
        ray->tfar = -INFINITY;
}

void embreeError(void*, RTCError code, const char* msg) {
    std::fprintf(stderr, "embree error %d: %s\n", int(code), msg ? msg : "");
}

// Möller-Trumbore in double, for the brute-force reference.
bool intersectTriangle(Vec3 o, Vec3 d, Vec3 a, Vec3 b, Vec3 c, double tMax, double* tHit) {
    auto sub = [](Vec3 p, Vec3 q) { return std::array<double, 3>{double(p.x) - q.x, double(p.y) - q.y, double(p.z) - q.z}; };
    auto crs = [](const std::array<double, 3>& u, const std::array<double, 3>& v) {
        return std::array<double, 3>{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    };
    auto dt = [](const std::array<double, 3>& u, const std::array<double, 3>& v) { return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]; };
    const std::array<double, 3> D{d.x, d.y, d.z};
    const auto e1 = sub(b, a), e2 = sub(c, a);
    const auto pv = crs(D, e2);
    const double det = dt(e1, pv);
    if (det == 0) return false;
    const auto tv = sub(o, a);
    const double u = dt(tv, pv) / det;
    if (u < 0 || u > 1) return false;
    const auto qv = crs(tv, e1);
    const double v = dt(D, qv) / det;
    if (v < 0 || u + v > 1) return false;
    const double t = dt(e2, qv) / det;
    if (t <= 0 || t >= tMax) return false;
    *tHit = t;
    return true;
}

}  // namespace

struct Scene::EmbreeState {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    unsigned quadGeomID = RTC_INVALID_GEOMETRY_ID, sphereGeomID = RTC_INVALID_GEOMETRY_ID;
    int quadCount = 0;
    std::vector<SphereGeom> spheres;
    ~EmbreeState() {
        if (scene) rtcReleaseScene(scene);
        if (device) rtcReleaseDevice(device);
    }
};

Scene::Scene(const SceneDesc& desc) : path_(desc.path), embree_(std::make_unique<EmbreeState>()) {
    bmin_ = {INFINITY, INFINITY, INFINITY};
    bmax_ = {-INFINITY, -INFINITY, -INFINITY};
    auto grow = [&](Vec3 p) {
        bmin_ = {std::min(bmin_.x, p.x), std::min(bmin_.y, p.y), std::min(bmin_.z, p.z)};
        bmax_ = {std::max(bmax_.x, p.x), std::max(bmax_.y, p.y), std::max(bmax_.z, p.z)};
    };
    for (const auto& q : desc.quads) {
        Primitive p{Primitive::Kind::Quad, q.material, {q.v[0], q.v[1], q.v[2], q.v[3]}, 0, {}, {}, 0, 0};
        const Vec3 c0 = cross(q.v[1] - q.v[0], q.v[2] - q.v[0]);
        const Vec3 c1 = cross(q.v[2] - q.v[0], q.v[3] - q.v[0]);
        p.triArea0 = 0.5f * length(c0);
        p.area = p.triArea0 + 0.5f * length(c1);
        p.n = normalize(c0 + c1);
        p.frame = Frame(p.n);
        const Vec3 gap = q.v[3] - (q.v[0] + q.v[2] - q.v[1]);
        p.parallelogram = length(gap) <= 1e-6f * std::max(1.0f, maxAbsComponent(q.v[0]));
        prims_.push_back(p);
        for (const auto& v : q.v) grow(v);
    }
    for (const auto& s : desc.spheres) {
        Primitive p{Primitive::Kind::Sphere, s.material, {s.center, {}, {}, {}}, s.radius, {}, {}, 0, 0};
        p.area = 4 * kPi * s.radius * s.radius;
        prims_.push_back(p);
        grow(s.center - Vec3{s.radius, s.radius, s.radius});
        grow(s.center + Vec3{s.radius, s.radius, s.radius});
    }

    lightOfPrim_.assign(prims_.size(), -1);
    std::vector<double> power;
    for (int i = 0; i < primitiveCount(); ++i) {
        const Material& m = prims_[i].material;
        features_.mirrors |= m.type == MaterialType::Mirror;
        features_.dielectrics |= m.type == MaterialType::Dielectric;
        if (m.isEmissive()) {
            lightOfPrim_[i] = static_cast<int>(lights_.size());
            lights_.push_back(i);
            power.push_back(double(m.Le) * kPi * prims_[i].area);  // Phi = Le pi A (Lambertian, one side)
        }
    }
    features_.spheres = !desc.spheres.empty();
    for (const MediumDesc& m : desc.media) media_.emplace_back(m);
    features_.media = !media_.empty();
    features_.luminaires = static_cast<int>(lights_.size());
    lightDistribution_ = Distribution1D(power);
    lightPower_ = lightDistribution_.total();

    EmbreeState& e = *embree_;
    // TESTBED_EMBREE_CONFIG, if set, is Embree's device configuration. Embree
    // picks its kernels by CPU and they round differently, so e.g.
    // "isa=sse4.2" gives the same image bits on every CPU that has SSE4.2.
    const char* config = std::getenv("TESTBED_EMBREE_CONFIG");
    e.device = rtcNewDevice(config);
    if (!e.device)
        throw std::runtime_error(std::string("cannot create the Embree device") +
                                 (config ? std::string(" with TESTBED_EMBREE_CONFIG='") + config + "'" : ""));
    rtcSetDeviceErrorFunction(e.device, embreeError, nullptr);
    e.scene = rtcNewScene(e.device);
    // Robust mode: watertight edges between the room's quads, so no light leaks at corners.
    rtcSetSceneFlags(e.scene, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(e.scene, RTC_BUILD_QUALITY_HIGH);
    e.quadCount = static_cast<int>(desc.quads.size());
    if (!desc.quads.empty()) {
        RTCGeometry g = rtcNewGeometry(e.device, RTC_GEOMETRY_TYPE_QUAD);
        auto* vb = static_cast<float*>(
            rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 4 * desc.quads.size()));
        auto* ib = static_cast<unsigned*>(
            rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4, 4 * sizeof(unsigned), desc.quads.size()));
        for (size_t i = 0; i < desc.quads.size(); ++i)
            for (int k = 0; k < 4; ++k) {
                vb[12 * i + 3 * k + 0] = desc.quads[i].v[k].x;
                vb[12 * i + 3 * k + 1] = desc.quads[i].v[k].y;
                vb[12 * i + 3 * k + 2] = desc.quads[i].v[k].z;
                ib[4 * i + k] = static_cast<unsigned>(4 * i + k);
            }
        rtcCommitGeometry(g);
        e.quadGeomID = rtcAttachGeometry(e.scene, g);
        rtcReleaseGeometry(g);
    }
    if (!desc.spheres.empty()) {
        for (const auto& s : desc.spheres) e.spheres.push_back({s.center, s.radius});
        RTCGeometry g = rtcNewGeometry(e.device, RTC_GEOMETRY_TYPE_USER);
        rtcSetGeometryUserPrimitiveCount(g, static_cast<unsigned>(e.spheres.size()));
        rtcSetGeometryUserData(g, e.spheres.data());
        rtcSetGeometryBoundsFunction(g, sphereBounds, nullptr);
        rtcSetGeometryIntersectFunction(g, sphereIntersect);
        rtcSetGeometryOccludedFunction(g, sphereOccluded);
        rtcCommitGeometry(g);
        e.sphereGeomID = rtcAttachGeometry(e.scene, g);
        rtcReleaseGeometry(g);
    }
    rtcCommitScene(e.scene);
    rtc_ = e.scene;
    quadGeomID_ = e.quadGeomID;
    quadCount_ = e.quadCount;
}

Scene::~Scene() = default;

void* Scene::embreeHandle() const { return embree_->scene; }

std::optional<SurfaceHit> Scene::intersectBruteForce(const Ray& ray) const {
    double best = ray.tMax;
    int bestPrim = -1;
    for (int i = 0; i < primitiveCount(); ++i) {
        const Primitive& p = prims_[i];
        double t;
        if (p.kind == Primitive::Kind::Quad) {
            if ((intersectTriangle(ray.o, ray.d, p.v[0], p.v[1], p.v[2], best, &t) ||
                 intersectTriangle(ray.o, ray.d, p.v[0], p.v[2], p.v[3], best, &t)))
                best = t, bestPrim = i;
        } else if (intersectSphere({p.v[0], p.radius}, ray.o, ray.d, 0, best, &t)) {
            best = t, bestPrim = i;
        }
    }
    if (bestPrim < 0) return std::nullopt;
    SurfaceHit h;
    h.prim = bestPrim;
    h.t = static_cast<float>(best);
    const Primitive& p = prims_[bestPrim];
    h.p = ray.o + ray.d * h.t;
    h.ng = p.kind == Primitive::Kind::Quad ? p.n : normalize(h.p - p.v[0]);
    h.frame = Frame(h.ng);
    return h;
}

float Scene::lightPickPmf(int prim) const {
    const int li = lightOfPrim_[prim];
    return li < 0 ? 0.0f : lightDistribution_.pmf(li);
}

float Scene::lightPdfA(int prim) const {
    const int li = lightOfPrim_[prim];
    return li < 0 ? 0.0f : lightDistribution_.pmf(li) / prims_[prim].area;
}

}  // namespace tb
