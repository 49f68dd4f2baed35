// Variance-aware MIS for paths of three or more vertices: the footprint
// model of emission_mis.h for every path length, measured instead of modelled.
// The balance heuristic weighs strategies as inverse-second-moment weights
// would (for a strategy used alone, m2_i = int f^2 / p_i), but what should
// be weighed is each one's variance V_i = m2_i - mu^2 (Veach 1997, thm. 9.2:
// the heuristic's loss is that missing mu^2 term). A camera strategy (t >= 2)
// takes one sample per pixel and pass, so its variance is m2 - mu^2; the
// t = 1 splats land at random in the pixel (a compound Poisson sum) and their
// variance is m2 itself. So each camera strategy's density is scaled by
//   c_s = kappa_s = m2_s / (m2_s - mu^2) >= 1,   t = 1: c = 1,
//   w_s = (c_s p_s)^beta / sum_i (c_i p_i)^beta,
// which is footprint's kappa for two-vertex paths. This is variance-aware MIS
// in the sense of Grittmann, Georgiev, Slusallek and Krivanek 2019 ("Variance-
// Aware Multiple Importance Sampling", ACM TOG 38(6)), whose c_i = 1 / V_i we
// measured first: it lost 7-15% on scene1 and scene2, where the techniques are
// complementary and the heuristic's own per-path adaptation already does
// most of the work; the ratio above keeps it and corrects only the mu^2 term.
//
// m1 = E[v] and m2 = E[v^2] of the unweighted contributions v come from the
// passes already rendered, per 16 x 16 block of pixels, path length n and
// strategy (the block mean stands in for each pixel's mu: that can only lower
// kappa, towards the plain heuristic). In a furnace the camera strategy s = 0
// is exact (V = 0, kappa clamped at 1e6) and takes the whole weight. Weights
// still sum to one over the strategies of every path, and a pass uses only
// what earlier passes measured, so each pass is unbiased. Statistics are
// collected in the first kPasses passes and used from pass kFirstUse on
// (before that, for strategies not seen yet and for n > kMaxVertices:
// the plain heuristic).
//
// Why a measurement and not a model: footprint (emission_mis.h) models the
// pixel for two-vertex paths. Longer paths have the same flaw in the
// heuristics (one camera strategy per pixel and pass against the t = 1
// compound Poisson splats), but which side is noisy depends on the scene, so
// vmis=true (bdpt's default) measures it.
//
// Measured result (results/bdpt_emission/README.md): at equal spp and with
// the same seeds, the ratio form c_s = m2_s / (m2_s - mu^2) beats the plain
// heuristic on all nine seed scenes 0-8. The variant c_i = 1 / V_i was better
// on scenes 0, 3, 4, 6 and 7 but 7-15% worse in MSE on scenes 1 and 2.
//
// vcm's merges (vmis in vcm) keep c = 1, as the t = 1 splats do and for the
// same reason: a camera sample's merge sums over all N light subpaths of the
// pass, each within the radius rarely, a compound sum whose variance is its
// second moment; the mu^2 that c corrects belongs to strategies drawn once
// per pixel and pass. How much merges count against the connections is
// vcm's per-block choice (merge_choice.h) and, measured and left off,
// correlation-aware MIS (camis; results/merge_weights).
//
// Determinism: the sums of v and v^2 are film statistics merged in tile
// order, so the image is bit-identical for any thread count.
//
// Tests (mis_test): weights with random scales c in [1, 1e6] equal
// (c_s p_s)^b / sum_i (c_i p_i)^b and sum to 1; VarianceMis turns synthetic
// sums into kappa = m2 / (m2 - m1^2) per camera strategy (t = 1 and unseen
// strategies 1, nothing before pass 2, distinct slots); with 1 / V instead
// the test fails.
//
// Cost: one moments splat per camera strategy and sample, in the first
// kPasses passes only: 3.6-4.7% of a 32-spp bdpt run's time (user CPU time,
// one thread, 160x120, scenes 1, 3, 4 and 7). Memory estimate:
// width x height x (N + 2)(N + 3) / 2 x 12 bytes for N = --max-bounces.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace tb {

class VarianceMis {
public:
    static constexpr int kBlock = 16;        // pixels per block side
    static constexpr int kMaxVertices = 8;   // longest path (s + t) that is adapted
    static constexpr int kPasses = 8;        // passes that collect statistics (2048 samples per block)
    static constexpr int kFirstUse = 2;      // first pass whose weights use them

    // Slots for an image of width x height and paths of up to maxVertices.
    void init(int width, int height, int maxVertices);
    size_t slots() const { return size_t(blocks_) * perBlock_; }
    // Whether the pass now starting collects statistics.
    bool collecting() const { return passesDone_ < kPasses; }
    // Slot of the sum of v (k = 0) or v^2 (k = 1) of strategy s of n-vertex
    // paths in the block of raster point (x, y); -1 if n is not adapted.
    int64_t slot(float x, float y, int n, int s, int k) const;
    // After a pass: recompute every c from the sums of all passes so far.
    void update(const std::vector<double>& stats, int64_t passesDone);
    // c_0 .. c_{n-1} for n-vertex paths through raster point (x, y); nullptr:
    // not adapted (the plain heuristic).
    const float* scales(float x, float y, int n) const;

    // Facts for the report.
    int64_t passesUsed() const { return passesDone_ < kPasses ? passesDone_ : kPasses; }
    int blocksAdapted() const { return blocksAdapted_; }

private:
    int block(float x, float y) const;
    int offset(int n) const { return 2 * (n * (n - 1) / 2 - 3); }  // 2 * sum_{m=3}^{n-1} m
    int width_ = 0, height_ = 0, blocksX_ = 0, blocks_ = 0, nMax_ = 2, perBlock_ = 0;
    int64_t passesDone_ = 0;
    int blocksAdapted_ = 0;
    std::vector<float> c_;       // per block: sum_{n=3}^{nMax} n scales
    std::vector<uint8_t> ready_; // per block and n: c_ valid
};

}  // namespace tb
