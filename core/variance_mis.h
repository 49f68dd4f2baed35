// Variance-aware MIS (Grittmann, Georgiev, Slusallek and Krivanek 2019,
// "Variance-Aware Multiple Importance Sampling", ACM TOG 38(6)): the balance
// or power heuristic with each strategy's density scaled by c_i = 1 / V_i, the
// inverse of the variance of that strategy's own (unweighted) pixel estimate,
//   w_s = (c_s p_s)^beta / sum_i (c_i p_i)^beta.
// Weights still sum to one over the strategies of every path, so each pass is
// unbiased as long as its c_i were fixed before it began. The c_i come from the
// passes already rendered: per 16 x 16 block of pixels, per path length n
// (vertices) and strategy s, the sums of v and v^2 of every unweighted
// contribution v. For a camera strategy (t >= 2), one sample per pixel per
// pass: V = E[v^2] - E[v]^2. For t = 1, the pixel's pass estimate is a sum of
// splats landing at random (compound Poisson): V = E[sum of v^2] per pixel and
// pass, with no -E[v]^2 term. This is the footprint model of emission_mis.h
// for every path length, measured instead of modelled: in a furnace the
// camera strategy s = 0 is exact (V = 0) and gets the whole weight.
//
// Guards (a rare strategy seen few times must not get a huge c): a strategy
// with no contribution yet in its block gets the smallest c of the others;
// V is clamped to >= 1e-6 of the block's largest; statistics are collected in
// the first kPasses passes only and used from pass kFirstUse on (before that,
// and for n > kMaxVertices, every c_i = 1: the plain heuristic).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace tb {

class VarianceMis {
public:
    static constexpr int kBlock = 16;        // pixels per block side
    static constexpr int kMaxVertices = 8;   // longest path (s + t) that is adapted
    static constexpr int kPasses = 16;       // passes that collect statistics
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
