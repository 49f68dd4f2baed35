#include "core/scene/camera.h"

#include <cmath>
#include <stdexcept>

namespace tb {

Camera::Camera(const CameraParams& p, int width, int height) : params_(p), width_(width), height_(height) {
    if (width <= 0 || height <= 0) throw std::invalid_argument("image size must be positive");
    if (!(p.vfovDeg > 0 && p.vfovDeg < 180)) throw std::invalid_argument("vfov must be in (0, 180) degrees");
    eye_ = p.lookfrom;
    const Vec3 gaze = p.lookat - p.lookfrom;
    if (!(length(gaze) > 0)) throw std::invalid_argument("lookat must differ from lookfrom");
    forward_ = normalize(gaze);
    const Vec3 r = cross(forward_, p.vup);
    if (!(length(r) > 1e-6f)) throw std::invalid_argument("vup must not be parallel to the gaze direction");
    right_ = normalize(r);
    up_ = cross(right_, forward_);
    d_ = 0.5f * float(height) / std::tan(0.5f * p.vfovDeg * kPi / 180.0f);
}

Ray Camera::generateRay(float rx, float ry) const {
    const Vec3 d = forward_ * d_ + right_ * (rx - 0.5f * float(width_)) + up_ * (0.5f * float(height_) - ry);
    return {eye_, normalize(d), INFINITY};
}

float Camera::pdfW(Vec3 w) const {
    const float c = dot(w, forward_);
    if (c <= 0) return 0;
    return d_ * d_ / (c * c * c * float(width_) * float(height_));
}

std::optional<CameraConnection> Camera::connect(Vec3 p) const {
    const Vec3 toP = p - eye_;
    const float dist = length(toP);
    if (!(dist > 0)) return std::nullopt;
    const Vec3 w = toP / dist;
    const float c = dot(w, forward_);
    if (c <= 0) return std::nullopt;
    const float s = d_ / c;  // distance to the raster plane along w
    const float rx = dot(w, right_) * s + 0.5f * float(width_);
    const float ry = 0.5f * float(height_) - dot(w, up_) * s;
    if (!(rx >= 0 && rx < float(width_) && ry >= 0 && ry < float(height_))) return std::nullopt;
    CameraConnection cc;
    cc.rasterX = rx;
    cc.rasterY = ry;
    cc.wi = -w;
    cc.dist = dist;
    cc.pdfW = pdfW(w);
    cc.We = cc.pdfW;
    return cc;
}

}  // namespace tb
