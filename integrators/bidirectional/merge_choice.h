// Where vcm merges: a per-block choice between vcm (connections + merges)
// and vc (the connections alone, eta = 0 in the MIS) from measured second
// moments and a deterministic cost, in the spirit of Grittmann, Yazici,
// Georgiev and Slusallek 2022 ("Efficiency-aware multiple importance sampling
// for bidirectional rendering algorithms", ACM TOG 41(4)), who choose per
// pixel whether to merge; here per 16 x 16 block, as variance_mis.h measures.
//
// Measurement: in the first kPasses passes every block merges, and each
// camera sample adds, from the same paths, two estimates of its pixel:
//   F_vcm = the camera-side value (t >= 2 connections, s = 0, merges) with vcm's weights,
//   F_vc  = the same connections weighted with eta = 0 (mode=vc's weights),
// their sums and sums of squares per block, and likewise every t = 1 splat at
// its landing pixel with both weights. A pixel's variance per pass is
//   V = (m2_F - mu_F^2) + m2_splat
// (the splats are a compound Poisson sum: their variance is their second
// moment, as variance_mis.h argues; the block mean stands in for mu). The
// cost per pixel and pass is counted, not timed (images stay bit-identical
// for any thread count and reproducible from the seed):
//   C_vc  = c_ray (camera and shadow rays of the sample + light-path rays per path)
//   C_vcm = C_vc + c_query queries + c_photon photons visited + c_build stored / merging pixels
// (the map build amortised over the pixels that merge, so the choice is a
// fixed point found in a few sweeps). A block merges iff V_vcm C_vcm < V_vc C_vc.
// The per-operation costs are in units of one ray (merge_choice.cpp: how
// they were measured).
//
// Unbiasedness: the choice is made at the end of pass kPasses from the passes
// already rendered and frozen; each later pass is an unbiased (in the
// connections; consistent in the merges) estimator whatever the flags are,
// because a path's weights use the flag of the pixel its film point lies in
// (vcm.h: the camera pixel for t >= 2 and merges, the landing pixel for t = 1)
// and with the flag off eta = 0 for every strategy of that path, so the
// weights of each path's strategies still sum to one.
//
// Correlation-aware MIS (Grittmann, Georgiev and Slusallek 2021) multiplies a
// merge's density by c = cam / (cam + light - cam light) >= 1 / N, but their
// code (CorrelAwareVcm.cs) leaves primary merges uncorrected and the camera
// prefix of a merge behind delta vertices has acceptance min(p A, 1) = 1 at
// each delta vertex: with merge=first (vcm's default) it would change nothing,
// and it is not implemented.
//
// Modes: always (every block merges: vcm as before), moments (the choice
// above), checker (blocks merge in a fixed checkerboard from the first pass:
// a test of the per-pixel MIS, not a rendering choice).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace tb {

class MergeChoice {
public:
    enum class Mode { Always, Moments, Checker };
    static constexpr int kBlock = 16;   // pixels per block side (variance_mis.h's)
    static constexpr int kPasses = 8;   // passes that measure (2048 samples per block)
    // Per block: sums of v and v^2 of F_vcm, F_vc, the vcm splats, the vc
    // splats; then rays, range queries and photons visited.
    enum Slot { kCamVcm = 0, kCamVc = 2, kSplatVcm = 4, kSplatVc = 6, kRays = 8, kQueries = 9, kPhotons = 10, kPerBlock = 11 };

    static Mode parse(const std::string& s);  // throws std::invalid_argument naming the valid modes
    static const char* name(Mode m);

    void init(Mode mode, int width, int height, size_t firstSlot);
    Mode mode() const { return mode_; }
    size_t slots() const { return mode_ == Mode::Moments ? size_t(blocks_) * kPerBlock : 0; }
    // Whether the pass now starting measures (moments only).
    bool collecting() const { return mode_ == Mode::Moments && passesDone_ < kPasses; }
    // Film statistics slot `k` (Slot) of the block of raster point (x, y).
    uint32_t slot(float x, float y, int k) const { return uint32_t(firstSlot_ + size_t(block(x, y)) * kPerBlock + k); }
    // Whether the pixel containing raster point (x, y) merges in the pass now starting.
    bool merges(float x, float y) const { return merge_[size_t(block(x, y))] != 0; }
    // Whether any block merges (else no map is built and no query made).
    bool any() const { return merging_ > 0; }
    // After a pass: at the end of pass kPasses, choose from the sums.
    // lightRaysPerPath: rays of the light subpaths per path and pass;
    // storedPerPass: light vertices in the map per pass.
    void update(const std::vector<double>& stats, int64_t passesDone, double lightRaysPerPath, double storedPerPass);

    // Facts for the report.
    int64_t passesUsed() const { return passesDone_ < kPasses ? passesDone_ : kPasses; }
    int blocks() const { return blocks_; }
    int blocksMerging() const { return merging_; }

    // Cost of one operation in units of one ray (merge_choice.cpp).
    static const double kQueryCost, kPhotonCost, kBuildCost;

private:
    int block(float x, float y) const;
    Mode mode_ = Mode::Always;
    int width_ = 0, height_ = 0, blocksX_ = 0, blocks_ = 0;
    size_t firstSlot_ = 0;
    int64_t passesDone_ = 0;
    int merging_ = 0;
    std::vector<uint8_t> merge_;  // per block
};

}  // namespace tb
