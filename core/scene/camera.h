// Pinhole camera: lookfrom / lookat / vup / vertical field of view, raster
// coordinates in pixels with (0, 0) at the top-left corner.
//
// Importance is normalised per pixel of unit raster area (box filter): a
// direction at angle theta to the optical axis lands on the raster plane at
// distance d = H / (2 tan(vfov/2)) pixels, where one pixel subtends
// cos^3(theta) / d^2 sr. Choosing a pixel uniformly and a point in it gives
//   pdfW(w) = d^2 / (cos^3(theta) W H),
// and the light-tracing estimate of a pixel, per light path with N = W H light
// paths per pass, uses the same quantity as We (Veach 1997, sec. 10.3).
#pragma once

#include <optional>

#include "core/util/math.h"

namespace tb {

struct CameraParams {
    Vec3 lookfrom{2.6f, 2.04f, -2.8f};
    Vec3 lookat{0.0f, 0.8f, 0.0f};
    Vec3 vup{0.0f, 1.0f, 0.0f};
    float vfovDeg = 73.0f;
};

struct CameraConnection {
    float rasterX = 0, rasterY = 0;
    Vec3 wi;          // unit direction from the point toward the eye
    float dist = 0;
    float We = 0;     // importance per unit solid angle at the eye, with 1/(W H)
    float pdfW = 0;   // density of the camera generating -wi, same normalisation
};

class Camera {
public:
    Camera(const CameraParams& p, int width, int height);
    Ray generateRay(float rasterX, float rasterY) const;
    // Where a point projects, with importance; nullopt if outside the image or behind.
    std::optional<CameraConnection> connect(Vec3 p) const;
    // Density over the whole image of generating direction w (unit).
    float pdfW(Vec3 w) const;
    Vec3 position() const { return eye_; }
    Vec3 forward() const { return forward_; }
    int width() const { return width_; }
    int height() const { return height_; }
    const CameraParams& params() const { return params_; }

private:
    CameraParams params_;
    Vec3 eye_, forward_, right_, up_;
    float d_ = 1;  // raster-plane distance in pixels
    int width_, height_;
};

}  // namespace tb
