// Participating media: boxes of heterogeneous density with no surface
// (index-matched), a majorant grid over each, and the two tracking estimators
// every volumetric integrator uses (Woodcock et al. 1965; Novak et al. 2014;
// pbrt-v4 sec. 11.2 and 14.1).
//
// Density grid: nx x ny x nz voxels, x fastest. Voxel (i, j, k) has its centre at
//   lo + ((i + 0.5) / nx, (j + 0.5) / ny, (k + 0.5) / nz) * (hi - lo),
// the density between centres is trilinear, and within half a voxel of a face it
// is clamped to the border voxels (clamp-to-edge). sigma_t = SIGMA_T * d / 255.
//
// Majorant grid: coarse cells of about kMajorantCellVoxels voxels a side, each
// holding the largest sigma_t of the voxels its trilinear support reaches (so
// it bounds sigma_t everywhere in the cell), traversed by a 3-D DDA (Amanatides
// and Woo 1987). MajorantMode::Global uses the box's one largest sigma_t
// instead, for comparison. The same cells also hold their mean sigma_t, for
// transmittanceApprox: a deterministic stand-in for the transmittance in the
// densities of bidirectional MIS, never in an estimate.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "core/util/math.h"
#include "core/sampling/rng.h"
#include "core/input/scene_desc.h"

namespace tb {

enum class MajorantMode { Grid, Global };

inline constexpr int kMajorantCellVoxels = 8;

class Medium {
public:
    explicit Medium(const MediumDesc& d, int cellVoxels = kMajorantCellVoxels);

    Vec3 lo() const { return lo_; }
    Vec3 hi() const { return hi_; }
    float albedo() const { return albedo_; }
    float g() const { return g_; }
    float sigmaT(Vec3 p) const;  // trilinear, clamp-to-edge; 0 outside the box
    float globalMajorant() const { return global_; }
    int majorantRes(int axis) const { return mres_[axis]; }
    float majorantCell(int x, int y, int z) const { return maj_[(size_t(z) * mres_[1] + y) * mres_[0] + x]; }
    float meanCell(size_t index) const { return mean_[index]; }

    // Parametric range of the ray (d unit) inside the box, clipped to [0, tMax].
    bool clip(Vec3 o, Vec3 d, float tMax, float* t0, float* t1) const;

    // Calls f(tA, tB, sigmaMajorant) for consecutive segments covering [t0, t1]
    // (d unit) until f returns false.
    template <class F>
    void forEachMajorant(Vec3 o, Vec3 d, float t0, float t1, MajorantMode mode, F&& f) const;
    // The same over the cells of the majorant grid: f(tA, tB, cell index).
    template <class F>
    void forEachCell(Vec3 o, Vec3 d, float t0, float t1, F&& f) const;

private:
    Vec3 lo_, hi_, invExtent_;
    float albedo_ = 0, g_ = 0;
    int n_[3] = {1, 1, 1};
    std::vector<float> sigma_;  // per voxel, x fastest
    int mres_[3] = {1, 1, 1};
    std::vector<float> maj_;
    std::vector<float> mean_;  // per cell: the mean sigma_t of the voxels whose centres it holds
    float global_ = 0;
};

struct MediumInteraction {
    Vec3 p;
    float t = 0;  // along the (unit-direction) ray
    const Medium* medium = nullptr;
};

// Delta (Woodcock) tracking: the first real collision along ray (d unit) in
// (0, tMax), sampled with density T(t) sigma_t(t); nullopt with probability T(tMax).
std::optional<MediumInteraction> sampleCollision(const std::vector<Medium>& media, const Ray& ray, float tMax, Rng& rng,
                                                 MajorantMode mode = MajorantMode::Grid);

// Ratio tracking (Cramer 1978; Novak et al. 2014): an unbiased estimate of the
// transmittance from o to o + tMax d (d of any length), the product of
// (1 - sigma_t / sigma_majorant) over tentative collisions.
float transmittanceRatio(const std::vector<Medium>& media, Vec3 o, Vec3 d, float tMax, Rng& rng,
                         MajorantMode mode = MajorantMode::Grid);
// The same by delta tracking: 1 if no real collision, else 0 (tests).
float transmittanceDelta(const std::vector<Medium>& media, Vec3 o, Vec3 d, float tMax, Rng& rng,
                         MajorantMode mode = MajorantMode::Grid);

// exp(-tau) with tau the optical depth from a to b through the cells' mean
// sigma_t: deterministic and symmetric in a and b, for the densities of MIS
// weights (every strategy of a path sees the same value, so the weights still
// sum to one), close to the transmittance where the density is smooth over a cell.
float transmittanceApprox(const std::vector<Medium>& media, Vec3 a, Vec3 b);

MajorantMode parseMajorantMode(const std::string& s);  // "grid" | "global"; throws std::invalid_argument

template <class F>
void Medium::forEachMajorant(Vec3 o, Vec3 d, float t0, float t1, MajorantMode mode, F&& f) const {
    if (!(t1 > t0)) return;
    if (mode == MajorantMode::Global) {
        f(t0, t1, global_);
        return;
    }
    forEachCell(o, d, t0, t1, [&](float a, float b, size_t cell) { return f(a, b, maj_[cell]); });
}

template <class F>
void Medium::forEachCell(Vec3 o, Vec3 d, float t0, float t1, F&& f) const {
    if (!(t1 > t0)) return;
    // Grid space: the box is [0, mres]^3, t unchanged.
    float pos[3], dir[3], nextT[3], deltaT[3];
    int cell[3], step[3], stop[3];
    for (int a = 0; a < 3; ++a) {
        const float s = invExtent_[a] * float(mres_[a]);
        pos[a] = (o[a] - lo_[a]) * s + d[a] * s * t0;
        dir[a] = d[a] * s;
        cell[a] = std::clamp(int(std::floor(pos[a])), 0, mres_[a] - 1);
        if (dir[a] == 0) {
            nextT[a] = INFINITY, deltaT[a] = 0, step[a] = 0, stop[a] = -2;
        } else if (dir[a] > 0) {
            nextT[a] = t0 + (float(cell[a] + 1) - pos[a]) / dir[a];
            deltaT[a] = 1 / dir[a], step[a] = 1, stop[a] = mres_[a];
        } else {
            nextT[a] = t0 + (float(cell[a]) - pos[a]) / dir[a];
            deltaT[a] = -1 / dir[a], step[a] = -1, stop[a] = -1;
        }
    }
    float t = t0;
    for (;;) {
        const int a = nextT[0] < nextT[1] ? (nextT[0] < nextT[2] ? 0 : 2) : (nextT[1] < nextT[2] ? 1 : 2);
        const float tEnd = std::max(t, std::min(t1, nextT[a]));
        if (!f(t, tEnd, (size_t(cell[2]) * mres_[1] + cell[1]) * mres_[0] + cell[0])) return;
        if (tEnd >= t1) return;
        t = tEnd;
        cell[a] += step[a];
        if (cell[a] == stop[a]) return;
        nextT[a] += deltaT[a];
    }
}

}  // namespace tb
