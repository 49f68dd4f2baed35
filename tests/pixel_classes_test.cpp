// Pixel classes (experiments/pixel_classes.h) on scene4, whose one luminaire
// is the 0.1 m square x, z in [-0.05, 0.05] at y = 2.8, facing down, with
// nothing between it and a camera below it.
#include <gtest/gtest.h>

#include <cmath>

#include "core/scene/camera.h"
#include "core/scene/scene.h"
#include "experiments/pixel_classes.h"
#include "tests/test_util.h"

namespace {

using tb::PixelClass;

int64_t count(const tb::PixelClasses& pc, PixelClass c) { return pc.count[static_cast<int>(c)]; }

void expectPartition(const tb::PixelClasses& pc) {
    std::array<int64_t, tb::kPixelClassCount> n{};
    for (PixelClass c : pc.cls) ++n[static_cast<int>(c)];
    EXPECT_EQ(n, pc.count);  // the counts are those of the per-pixel classes
    int64_t total = 0;
    for (int64_t k : pc.count) total += k;
    EXPECT_EQ(total, int64_t(pc.width) * pc.height);  // every pixel in exactly one class
    EXPECT_EQ(pc.cls.size(), size_t(pc.width) * pc.height);
}

// How many of pixel (x, y)'s 8 x 8 probes (raster positions, pixel_classes.h) satisfy f(rx, ry).
template <class F>
int probesWhere(int x, int y, F&& f) {
    const int P = tb::kProbesPerAxis;
    int n = 0;
    for (int k = 0; k < P * P; ++k) n += f(float(x) + (float(k % P) + 0.5f) / P, float(y) + (float(k / P) + 0.5f) / P);
    return n;
}
// The same for the probes' primary rays: f(ray).
template <class F>
int probeRaysWhere(const tb::Camera& camera, int x, int y, F&& f) {
    return probesWhere(x, y, [&](float rx, float ry) { return f(camera.generateRay(rx, ry)); });
}

// Looking straight up at the fixture from 2 m below it (camera at y = 0.8),
// 16 x 16 pixels, tan(vfov / 2) = 0.08: the raster distance is
// 8 / 0.08 = 100 pixels, so the 0.1 m square spans 0.1 / 2 * 100 = 5 pixels
// centred on the image centre (8, 8), raster [5.5, 10.5] on both axes. Probes
// sit at 1/16, 3/16, ... of a pixel, never on the edge at x.5. Hence
//   luminaire:      pixels 6..9 on both axes, wholly inside: 4 x 4 = 16
//   luminaire_edge: pixels 5..10 on both axes less those: 6 x 6 - 16 = 20
//                   (pixel 5 covers [5, 6]: half of its probes hit)
//   beside:         pixels 4..11 on both axes less 5..10: 8 x 8 - 36 = 28
//   rest:           16 x 16 - 64 = 192
TEST(PixelClasses, Scene4HeadOnCountsFromTheGeometry) {
    const auto scene = tbtest::loadScene("scene4.geom");
    tb::CameraParams cp;
    cp.lookfrom = {0, 0.8f, 0};
    cp.lookat = {0, 2.8f, 0};
    cp.vup = {0, 0, 1};
    cp.vfovDeg = float(2 * std::atan(0.08) * 180 / M_PI);
    const tb::PixelClasses pc = tb::computePixelClasses(*scene, tb::Camera(cp, 16, 16));
    expectPartition(pc);
    EXPECT_EQ(count(pc, PixelClass::luminaire), 16);
    EXPECT_EQ(count(pc, PixelClass::luminaireEdge), 20);
    EXPECT_EQ(count(pc, PixelClass::beside), 28);
    EXPECT_EQ(count(pc, PixelClass::rest), 192);
    EXPECT_EQ(count(pc, PixelClass::specular), 0);  // no mirror or glass in scene4
    EXPECT_EQ(count(pc, PixelClass::caustic), 0);
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x) {
            const auto in = [&](int lo, int hi) { return x >= lo && x <= hi && y >= lo && y <= hi; };
            const PixelClass want = in(6, 9) ? PixelClass::luminaire : in(5, 10) ? PixelClass::luminaireEdge
                                  : in(4, 11) ? PixelClass::beside : PixelClass::rest;
            EXPECT_EQ(pc.at(x, y), want) << "pixel " << x << ", " << y;
        }
}

// The default camera sees the fixture nearly edge-on. Counts derived without
// tracing rays: the square's corners projected to the raster (Camera::connect),
// then each probe tested against the projected convex quadrilateral (the
// fixture is unoccluded from the camera).
TEST(PixelClasses, Scene4DefaultCameraMatchesTheProjectedSquare) {
    const auto scene = tbtest::loadScene("scene4.geom");
    const int W = 32, H = 24, P = tb::kProbesPerAxis;
    const tb::Camera camera(tb::CameraParams{}, W, H);
    const tb::PixelClasses pc = tb::computePixelClasses(*scene, camera);
    expectPartition(pc);
    float qx[4], qy[4];
    const float cx[4] = {-0.05f, 0.05f, 0.05f, -0.05f}, cz[4] = {-0.05f, -0.05f, 0.05f, 0.05f};
    for (int i = 0; i < 4; ++i) {
        const auto c = camera.connect({cx[i], 2.8f, cz[i]});
        ASSERT_TRUE(c) << "corner " << i << " outside the image";
        qx[i] = c->rasterX, qy[i] = c->rasterY;
    }
    const auto inside = [&](float x, float y) {  // same side of all four edges
        int pos = 0, neg = 0;
        for (int i = 0; i < 4; ++i) {
            const int j = (i + 1) % 4;
            const float e = (qx[j] - qx[i]) * (y - qy[i]) - (qy[j] - qy[i]) * (x - qx[i]);
            pos += e > 0, neg += e < 0;
        }
        return pos == 0 || neg == 0;
    };
    std::vector<int> hits(size_t(W) * H, 0);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) hits[size_t(y) * W + x] = probesWhere(x, y, inside);
    int64_t full = 0, some = 0;
    for (int h : hits) full += h == P * P, some += h > 0 && h < P * P;
    EXPECT_EQ(count(pc, PixelClass::luminaire), full);
    EXPECT_EQ(count(pc, PixelClass::luminaireEdge), some);
    EXPECT_GT(some, 0);
    std::printf("scene4 at %dx%d: %lld luminaire, %lld luminaire_edge, %lld beside, %lld rest\n", W, H,
                (long long)count(pc, PixelClass::luminaire), (long long)count(pc, PixelClass::luminaireEdge),
                (long long)count(pc, PixelClass::beside), (long long)count(pc, PixelClass::rest));
    // rest is the complement of the luminaire pixels and their 8 neighbours.
    const std::vector<char> rest = pc.indirectMask();
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            bool near = false;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx)
                    if (x + dx >= 0 && y + dy >= 0 && x + dx < W && y + dy < H) near |= hits[size_t(y + dy) * W + x + dx] > 0;
            EXPECT_EQ(bool(rest[size_t(y) * W + x]), !near) << "pixel " << x << ", " << y;
        }
}

// Distance along o + t d (d unit) to the sphere (c, r), or infinity.
double sphereT(tb::Vec3 o, tb::Vec3 d, tb::Vec3 c, double r) {
    const double ox = o.x - c.x, oy = o.y - c.y, oz = o.z - c.z;
    const double b = ox * d.x + oy * d.y + oz * d.z, q = ox * ox + oy * oy + oz * oz - r * r, disc = b * b - q;
    if (disc <= 0) return INFINITY;
    const double t0 = -b - std::sqrt(disc), t1 = -b + std::sqrt(disc);
    return t0 > 1e-6 ? t0 : t1 > 1e-6 ? t1 : INFINITY;
}

// scene2 is the 6 x 3 x 6 m room alone, its floor a mirror and its ceiling
// the luminaire. From the default camera (inside the room) a probe's first
// hit is the floor exactly when the ray goes down and meets the plane y = 0
// within |x|, |z| <= 3 (the walls stand on the floor's edges). So a pixel is
// `specular` iff more than 32 of its probes do so (and it is not beside the
// ceiling: none is, at 32 x 24), and no pixel is `caustic`: every wall point
// sees the ceiling directly. Counts derived so, without tracing rays.
TEST(PixelClasses, Scene2MirrorFloorIsTheSpecularClass) {
    const auto scene = tbtest::loadScene("scene2.geom");
    const int W = 32, H = 24;
    const tb::Camera camera(tb::CameraParams{}, W, H);
    const tb::PixelClasses pc = tb::computePixelClasses(*scene, camera);
    expectPartition(pc);
    int64_t want = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const int floor = probeRaysWhere(camera, x, y, [](const tb::Ray& r) {
                if (!(r.d.y < 0)) return false;
                const float t = -r.o.y / r.d.y, px = r.o.x + t * r.d.x, pz = r.o.z + t * r.d.z;
                return std::fabs(px) <= 3 && std::fabs(pz) <= 3;
            });
            const bool specular = 2 * floor > tb::kProbesPerAxis * tb::kProbesPerAxis;
            want += specular;
            if (specular) EXPECT_EQ(pc.at(x, y), PixelClass::specular) << "pixel " << x << ", " << y;
            else EXPECT_NE(pc.at(x, y), PixelClass::specular) << "pixel " << x << ", " << y;
        }
    EXPECT_EQ(count(pc, PixelClass::specular), want);
    EXPECT_GT(want, W * H / 4);
    EXPECT_EQ(count(pc, PixelClass::caustic), 0);
    std::printf("scene2 at %dx%d: %lld specular, %lld luminaire\n", W, H, (long long)want,
                (long long)count(pc, PixelClass::luminaire));
}

// scene5: a glass sphere (centre (0, 1, 0), radius 1) on the floor under the
// 1 x 1 m luminaire at y = 2.8. `specular`: more than 32 probes meet the
// sphere (nothing stands in front of it). `caustic`: the pixel centre's ray
// meets the floor first (before the sphere, within the room), and of the 64
// luminaire points of the rule (Scene::sampleLightPoint, the luminaire faces
// down, the floor up) more segments from the floor point pass through the
// sphere than miss it; both by ray-sphere and ray-plane algebra here.
TEST(PixelClasses, Scene5SphereAndItsCausticFromTheGeometry) {
    const auto scene = tbtest::loadScene("scene5.geom");
    const int W = 32, H = 24, S = tb::kCausticLightSamples;
    const tb::Camera camera(tb::CameraParams{}, W, H);
    const tb::PixelClasses pc = tb::computePixelClasses(*scene, camera);
    expectPartition(pc);
    const tb::Vec3 c{0, 1, 0};
    std::vector<tb::LightPoint> lights;
    for (int k = 0; k < S; ++k)
        lights.push_back(scene->sampleLightPoint((float(k) + 0.5f) / S, {(float(k % 8) + 0.5f) / 8, (float(k / 8) + 0.5f) / 8}));
    int64_t wantSpecular = 0, wantCaustic = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const PixelClass got = pc.at(x, y);
            if (got == PixelClass::luminaire || got == PixelClass::luminaireEdge || got == PixelClass::beside) continue;
            const int sphere = probeRaysWhere(camera, x, y, [&](const tb::Ray& r) { return std::isfinite(sphereT(r.o, r.d, c, 1)); });
            const bool specular = 2 * sphere > tb::kProbesPerAxis * tb::kProbesPerAxis;
            bool caustic = false;
            const tb::Ray r = camera.generateRay(float(x) + 0.5f, float(y) + 0.5f);
            if (!specular && r.d.y < 0) {
                const float t = -r.o.y / r.d.y;
                const tb::Vec3 p = r.o + r.d * t;
                if (std::fabs(p.x) <= 3 && std::fabs(p.z) <= 3 && t < sphereT(r.o, r.d, c, 1)) {
                    int through = 0;
                    for (const tb::LightPoint& lp : lights) {
                        const tb::Vec3 w = lp.p - p;
                        const double len = tb::length(w);
                        through += sphereT(p, w * float(1 / len), c, 1) < len;
                    }
                    caustic = through > S - through;
                }
            }
            wantSpecular += specular, wantCaustic += caustic;
            const PixelClass want = specular ? PixelClass::specular : caustic ? PixelClass::caustic : PixelClass::rest;
            EXPECT_EQ(got, want) << "pixel " << x << ", " << y;
        }
    EXPECT_EQ(count(pc, PixelClass::specular), wantSpecular);
    EXPECT_EQ(count(pc, PixelClass::caustic), wantCaustic);
    EXPECT_GT(wantSpecular, 0);
    EXPECT_GT(wantCaustic, 0);
    std::printf("scene5 at %dx%d: %lld specular, %lld caustic\n", W, H, (long long)wantSpecular, (long long)wantCaustic);
}

}  // namespace
