#include "core/scene/medium.h"

#include "core/util/stats.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <tuple>

namespace tb {

Medium::Medium(const MediumDesc& d, int cellVoxels)
    : lo_(d.lo), hi_(d.hi), albedo_(d.albedo), g_(d.g) {
    const Vec3 e = hi_ - lo_;
    invExtent_ = {1 / e.x, 1 / e.y, 1 / e.z};
    n_[0] = int(d.nx), n_[1] = int(d.ny), n_[2] = int(d.nz);
    sigma_.resize(d.density.size());
    const float scale = d.sigmaT / 255.0f;
    for (size_t i = 0; i < sigma_.size(); ++i) sigma_[i] = scale * float(d.density[i]);
    for (float s : sigma_) global_ = std::max(global_, s);
    cellVoxels = std::max(cellVoxels, 1);
    for (int a = 0; a < 3; ++a) mres_[a] = std::max(1, (n_[a] + cellVoxels - 1) / cellVoxels);
    maj_.assign(size_t(mres_[0]) * mres_[1] * mres_[2], 0.0f);
    // Cell c covers continuous voxel coordinates [c n / m, (c + 1) n / m); a point
    // at coordinate u interpolates voxels floor(u - 0.5) and floor(u - 0.5) + 1.
    auto range = [&](int a, int c, int* v0, int* v1) {
        const double u0 = double(c) * n_[a] / mres_[a], u1 = double(c + 1) * n_[a] / mres_[a];
        *v0 = std::clamp(int(std::floor(u0 - 0.5)), 0, n_[a] - 1);
        *v1 = std::clamp(int(std::floor(u1 - 0.5)) + 1, 0, n_[a] - 1);
    };
    for (int cz = 0; cz < mres_[2]; ++cz)
        for (int cy = 0; cy < mres_[1]; ++cy)
            for (int cx = 0; cx < mres_[0]; ++cx) {
                int x0, x1, y0, y1, z0, z1;
                range(0, cx, &x0, &x1), range(1, cy, &y0, &y1), range(2, cz, &z0, &z1);
                float m = 0;
                for (int z = z0; z <= z1; ++z)
                    for (int y = y0; y <= y1; ++y)
                        for (int x = x0; x <= x1; ++x) m = std::max(m, sigma_[(size_t(z) * n_[1] + y) * n_[0] + x]);
                maj_[(size_t(cz) * mres_[1] + cy) * mres_[0] + cx] = m;
            }
    // Mean grid: voxel v's centre, at coordinate v + 0.5, lies in cell floor((v + 0.5) m / n).
    mean_.assign(maj_.size(), 0.0f);
    std::vector<int> count(maj_.size(), 0);
    auto cellOf = [&](int a, int v) { return std::min(mres_[a] - 1, int((v + 0.5) * mres_[a] / n_[a])); };
    for (int z = 0; z < n_[2]; ++z)
        for (int y = 0; y < n_[1]; ++y)
            for (int x = 0; x < n_[0]; ++x) {
                const size_t c = (size_t(cellOf(2, z)) * mres_[1] + cellOf(1, y)) * mres_[0] + cellOf(0, x);
                mean_[c] += sigma_[(size_t(z) * n_[1] + y) * n_[0] + x];
                ++count[c];
            }
    for (size_t c = 0; c < mean_.size(); ++c) mean_[c] = count[c] ? mean_[c] / float(count[c]) : 0.0f;
}

float Medium::sigmaT(Vec3 p) const {
    int i[3], j[3];
    float f[3];
    for (int a = 0; a < 3; ++a) {
        const float u = (p[a] - lo_[a]) * invExtent_[a];
        if (!(u >= 0 && u <= 1)) return 0;
        const float x = u * float(n_[a]) - 0.5f;
        int k = int(std::floor(x));
        float t = x - float(k);
        if (k < 0) k = 0, t = 0;
        if (k >= n_[a] - 1) k = n_[a] - 1, t = 0;
        i[a] = k, j[a] = std::min(k + 1, n_[a] - 1), f[a] = t;
    }
    auto v = [&](int x, int y, int z) { return sigma_[(size_t(z) * n_[1] + y) * n_[0] + x]; };
    const float c00 = v(i[0], i[1], i[2]) + f[0] * (v(j[0], i[1], i[2]) - v(i[0], i[1], i[2]));
    const float c10 = v(i[0], j[1], i[2]) + f[0] * (v(j[0], j[1], i[2]) - v(i[0], j[1], i[2]));
    const float c01 = v(i[0], i[1], j[2]) + f[0] * (v(j[0], i[1], j[2]) - v(i[0], i[1], j[2]));
    const float c11 = v(i[0], j[1], j[2]) + f[0] * (v(j[0], j[1], j[2]) - v(i[0], j[1], j[2]));
    const float c0 = c00 + f[1] * (c10 - c00), c1 = c01 + f[1] * (c11 - c01);
    return c0 + f[2] * (c1 - c0);
}

bool Medium::clip(Vec3 o, Vec3 d, float tMax, float* t0, float* t1) const {
    float a = 0, b = tMax;
    for (int k = 0; k < 3; ++k) {
        const float inv = 1 / d[k];
        float tn = (lo_[k] - o[k]) * inv, tf = (hi_[k] - o[k]) * inv;
        if (tn > tf) std::swap(tn, tf);
        if (std::isnan(tn)) tn = -INFINITY;  // d[k] = 0 on a face
        if (std::isnan(tf)) tf = INFINITY;
        a = std::max(a, tn), b = std::min(b, tf);
    }
    *t0 = a, *t1 = b;
    return a < b;
}

MajorantMode parseMajorantMode(const std::string& s) {
    if (s == "grid") return MajorantMode::Grid;
    if (s == "global") return MajorantMode::Global;
    throw std::invalid_argument("majorant '" + s + "' (valid: grid, global)");
}

namespace {

struct Span {
    float t0, t1;
    const Medium* m;
};

// The boxes the ray crosses in (0, tMax), nearest first (they do not overlap).
void spans(const std::vector<Medium>& media, Vec3 o, Vec3 d, float tMax, std::vector<Span>& out) {
    out.clear();
    for (const Medium& m : media) {
        float t0, t1;
        if (m.clip(o, d, tMax, &t0, &t1)) out.push_back({t0, t1, &m});
    }
    if (out.size() > 1) std::sort(out.begin(), out.end(), [](const Span& a, const Span& b) { return a.t0 < b.t0; });
}

}  // namespace

std::optional<MediumInteraction> sampleCollision(const std::vector<Medium>& media, const Ray& ray, float tMax, Rng& rng,
                                                 MajorantMode mode) {
    thread_local std::vector<Span> sp;
    spans(media, ray.o, ray.d, tMax, sp);
    uint64_t steps = 0;
    for (const Span& s : sp) {
        std::optional<MediumInteraction> hit;
        s.m->forEachMajorant(ray.o, ray.d, s.t0, s.t1, mode, [&](float a, float b, float maj) {
            if (maj <= 0) return true;
            // Free flights against the majorant, restarted at each segment's end (memoryless).
            for (float t = a;;) {
                t -= std::log1p(-rng.uniform()) / maj;
                if (t >= b) return true;
                const Vec3 p = ray.o + ray.d * t;
                ++steps;
                if (rng.uniform() * maj < s.m->sigmaT(p)) {
                    hit = MediumInteraction{p, t, s.m};
                    return false;
                }
            }
        });
        if (hit) {
            threadCounters().trackingSteps += steps;
            ++threadCounters().mediumCollisions;
            return hit;
        }
    }
    threadCounters().trackingSteps += steps;
    return std::nullopt;
}

namespace {
template <bool kRatio>
float transmittanceImpl(const std::vector<Medium>& media, Vec3 o, Vec3 d, float tMax, Rng& rng, MajorantMode mode) {
    const float len = length(d);
    if (!(len > 0)) return 1;
    const Vec3 u = d * (1 / len);
    thread_local std::vector<Span> sp;
    spans(media, o, u, tMax * len, sp);
    if (sp.empty()) return 1;
    float T = 1;
    uint64_t steps = 0;
    for (const Span& s : sp) {
        s.m->forEachMajorant(o, u, s.t0, s.t1, mode, [&](float a, float b, float maj) {
            if (maj <= 0) return true;
            for (float t = a;;) {
                t -= std::log1p(-rng.uniform()) / maj;
                if (t >= b) return true;
                ++steps;
                const float ratio = s.m->sigmaT(o + u * t) / maj;
                if constexpr (kRatio) {
                    T *= std::max(0.0f, 1 - ratio);
                    if (T <= 0) return false;
                } else if (rng.uniform() < ratio) {
                    T = 0;
                    return false;
                }
            }
        });
        if (T <= 0) break;
    }
    Counters& c = threadCounters();
    c.trackingSteps += steps;
    ++c.transmittanceEstimates;
    return T <= 0 ? 0.0f : T;
}
}  // namespace

float transmittanceApprox(const std::vector<Medium>& media, Vec3 a, Vec3 b) {
    // Traced from the lexicographically smaller end, so that (a, b) and (b, a) give the same bits.
    if (std::tie(b.x, b.y, b.z) < std::tie(a.x, a.y, a.z)) std::swap(a, b);
    const Vec3 d = b - a;
    const float len = length(d);
    if (!(len > 0)) return 1;
    const Vec3 u = d * (1 / len);
    double tau = 0;
    for (const Medium& m : media) {
        float t0, t1;
        if (!m.clip(a, u, len, &t0, &t1)) continue;
        m.forEachCell(a, u, t0, t1, [&](float ta, float tb, size_t cell) {
            tau += double(tb - ta) * m.meanCell(cell);
            return true;
        });
    }
    return float(std::exp(-tau));
}

float transmittanceRatio(const std::vector<Medium>& media, Vec3 o, Vec3 d, float tMax, Rng& rng, MajorantMode mode) {
    return transmittanceImpl<true>(media, o, d, tMax, rng, mode);
}
float transmittanceDelta(const std::vector<Medium>& media, Vec3 o, Vec3 d, float tMax, Rng& rng, MajorantMode mode) {
    return transmittanceImpl<false>(media, o, d, tMax, rng, mode);
}

}  // namespace tb
