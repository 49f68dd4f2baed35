// Small value types and free functions for 3-D geometry.
// Conventions: right-handed, y up, metres. Directions are unit vectors unless
// the name says otherwise; wo points away from the surface toward the previous
// vertex, wi away from the surface toward the next one.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace tb {

inline constexpr float kPi = 3.14159265358979323846f;
inline constexpr float kInvPi = 0.31830988618379067154f;

struct Vec3 {
    float x = 0, y = 0, z = 0;
    constexpr Vec3() = default;
    constexpr Vec3(float x_, float y_, float z_) : x(x_), y(y_), z(z_) {}
    constexpr float operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
};

constexpr Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
constexpr Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
constexpr Vec3 operator-(Vec3 a) { return {-a.x, -a.y, -a.z}; }
constexpr Vec3 operator*(Vec3 a, float s) { return {a.x * s, a.y * s, a.z * s}; }
constexpr Vec3 operator*(float s, Vec3 a) { return a * s; }
constexpr Vec3 operator/(Vec3 a, float s) { return a * (1.0f / s); }
inline Vec3& operator+=(Vec3& a, Vec3 b) { return a = a + b; }

constexpr float dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr Vec3 cross(Vec3 a, Vec3 b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline float lengthSquared(Vec3 a) { return dot(a, a); }
inline float length(Vec3 a) { return std::sqrt(dot(a, a)); }
inline Vec3 normalize(Vec3 a) { return a / length(a); }
inline float maxAbsComponent(Vec3 a) {
    return std::max(std::max(std::fabs(a.x), std::fabs(a.y)), std::fabs(a.z));
}
inline bool isFinite(Vec3 a) {
    return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z);
}

// Orthonormal basis around n (Duff et al. 2017, "Building an Orthonormal Basis, Revisited").
struct Frame {
    Vec3 s, t, n;
    Frame() = default;
    explicit Frame(Vec3 n_) : n(n_) {
        const float sign = std::copysign(1.0f, n.z);
        const float a = -1.0f / (sign + n.z);
        const float b = n.x * n.y * a;
        s = {1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x};
        t = {b, sign + n.y * n.y * a, -n.y};
    }
    Vec3 toWorld(Vec3 v) const { return s * v.x + t * v.y + n * v.z; }
    Vec3 toLocal(Vec3 v) const { return {dot(v, s), dot(v, t), dot(v, n)}; }
};

struct Ray {
    Vec3 o, d;                 // d need not be unit length for shadow rays
    float tMax = INFINITY;
};

// Origin offset that avoids re-hitting the surface a ray leaves: a fixed
// 1e-4 m plus a term growing with the coordinate magnitude (float ulp at 64 m
// is 7.6e-6 m; 4e-6 relative is ~30 ulp), pushed along the geometric normal to
// the side the ray leaves toward.
inline Vec3 offsetRayOrigin(Vec3 p, Vec3 ng, Vec3 w) {
    const float eps = 1e-4f + 4e-6f * maxAbsComponent(p);
    return p + ng * (dot(ng, w) >= 0 ? eps : -eps);
}

inline Ray spawnRay(Vec3 p, Vec3 ng, Vec3 w) { return {offsetRayOrigin(p, ng, w), w, INFINITY}; }

// The same when the side is known in advance (reflection leaves on wo's side:
// sideNg = ng or -ng), so the offset need not wait for w.
inline Ray spawnRayOnSide(Vec3 p, Vec3 sideNg, Vec3 w) {
    const float eps = 1e-4f + 4e-6f * maxAbsComponent(p);
    return {p + sideNg * eps, w, INFINITY};
}

// Shadow ray between two surface points, both ends offset, stopping short of q.
inline Ray spawnRayTo(Vec3 p, Vec3 ngp, Vec3 q, Vec3 ngq) {
    const Vec3 d0 = q - p;
    const Vec3 o = offsetRayOrigin(p, ngp, d0);
    const Vec3 target = offsetRayOrigin(q, ngq, p - q);
    return {o, target - o, 1.0f - 1e-4f};
}

}  // namespace tb
