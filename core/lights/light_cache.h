// Spatial light selection (`light_sampler=spatial`): a uniform grid over the
// scene whose cells each hold one distribution over the luminaires, built
// the first time a query falls in the cell (pbrt-v3's
// SpatialLightDistribution, with visibility added). For a cell, at 8
// jittered points x (one per octant):
//
//   w_l(x) = I_l(x) (beta + (1 - beta) V_l(x)),   q_l = mean_x w_l(x) / sum_k w_k(x)
//
// with I_l the light tree's importance of light l alone (pbrt-v4
// LightBounds::Importance, no receiver normal) and V_l(x) one shadow ray to a
// point on l, traced for the lights with I_l >= tau sum_k I_k (the others
// count as occluded). The cell's distribution is (1 - alpha) q + alpha power,
// so every light that can emit keeps a probability. Sampling is one alias
// table lookup (Walker 1977, Vose 1991); pmf(p, l) is read from the same
// cell and is the table's own probability of l, so MIS stays consistent.
//
// A cell depends only on its index and the scene (its jitter and light
// points come from a counter-based Rng keyed by the index), so which thread
// builds it first does not change any image. Threads that race on a cell
// build it twice and keep the first published (compare-and-swap).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/render/integrator.h"
#include "core/lights/light_sampler.h"

namespace tb {

class SpatialLightCache {
public:
    static constexpr float kAlpha = 0.02f;  // share of the power distribution in every cell
    static constexpr float kBeta = 0.05f;   // weight an occluded light keeps of its importance
    static constexpr float kTau = 0.01f;    // lights below this share of sum I at a point get no shadow ray
    static constexpr int kPoints = 8;       // jittered points per cell, one per octant
    // Cells are dense (12 bytes a light) and their number grows with the light
    // count (about 216 N), so the worst case is 2.6 kB N^2: 170 MB at this
    // many lights. Above it LightSampler uses the tree instead.
    static constexpr int kMaxLights = 256;

    explicit SpatialLightCache(const Scene& scene);
    ~SpatialLightCache();
    SpatialLightCache(const SpatialLightCache&) = delete;
    SpatialLightCache& operator=(const SpatialLightCache&) = delete;

    LightChoice sample(Vec3 p, float u) const {
        const Cell& c = cellAt(p);
        const float x = u * float(lights_);
        const int bucket = std::min(static_cast<int>(x), lights_ - 1);
        const Entry& e = c.entries[bucket];
        const int l = x - float(bucket) < e.threshold ? bucket : e.alias;
        return {l, c.entries[l].pmf};
    }
    float pmf(Vec3 p, int light) const { return cellAt(p).entries[light].pmf; }

    // The cell holding p (points outside the grid take the nearest cell).
    int cellIndex(Vec3 p) const;
    int cellCount() const { return res_[0] * res_[1] * res_[2]; }
    float cellSize() const { return h_; }

    // What the run report gives: cells built so far, their summed build time
    // (over all threads) and the bytes held now.
    int cellsBuilt() const { return built_.load(std::memory_order_relaxed); }
    double cellBuildSeconds() const { return double(buildNs_.load(std::memory_order_relaxed)) * 1e-9; }
    uint64_t memoryBytes() const;

    struct Entry {
        float threshold;  // alias table: keep the bucket's own light if frac < threshold
        int alias;
        float pmf;  // probability of this light in the cell (not of the bucket)
    };

private:
    struct Cell {
        std::unique_ptr<Entry[]> entries;
    };

    const Cell& cellAt(Vec3 p) const {
        const int i = cellIndex(p);
        if (const Cell* c = cells_[i].load(std::memory_order_acquire)) return *c;
        return publish(i);
    }
    const Cell& publish(int index) const;
    std::unique_ptr<Cell> build(int index) const;

    const Scene& scene_;
    int lights_;
    std::vector<LightSampler::Block> blocks_;  // light l in lane l % 8 of block l / 8 (the tree's SIMD kernel)
    std::vector<double> power_;  // per light, normalised
    Vec3 origin_;
    float h_ = 1, invH_ = 1;
    int res_[3] = {1, 1, 1};
    std::unique_ptr<std::atomic<Cell*>[]> cells_;
    mutable std::atomic<int> built_{0};
    mutable std::atomic<int64_t> buildNs_{0};
};

// The run report's facts on a light sampler: its kind, build time, bytes,
// tree nodes, and for `spatial` the cells built, their build time and size.
void reportLightSampler(const LightSampler& lights, IntegratorStats& st);

}  // namespace tb
