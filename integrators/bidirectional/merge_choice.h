// Where vcm merges: a per-block choice between vcm (connections + merges)
// and vc (the connections alone, eta = 0 in the MIS) from measured second
// moments and a deterministic cost, in the spirit of Grittmann, Yazici,
// Georgiev and Slusallek 2022 ("Efficiency-aware multiple importance sampling
// for bidirectional rendering algorithms", ACM TOG 41(4)), who choose per
// pixel whether to merge; here per 16 x 16 block, as variance_mis.h measures.
//
// Passes 0 .. kFirst - 1 merge nowhere (vcm renders them as bdpt, with
// bdpt's code, vcm.h). Measurement: in passes kFirst .. kFirst + kPasses - 1
// (after vmis's scales are frozen) every block merges, and each camera
// sample adds, from the same paths, two estimates of its pixel:
//   F_vcm = the camera-side value (t >= 2 connections, s = 0, merges) with vcm's weights,
//   F_vc  = the same connections weighted with eta = 0 (mode=vc's weights),
// to per-pixel film sums, and every t = 1 splat adds its value under both
// weights to its landing pixel's. The image of a measured pass is F_vc and
// the vc splats: until the choice is made vcm's image is vc's, unbiased, so
// that a scene where merges do not pay loses nothing to their bias. After each measured pass the sums' growth
// is that pass's pixel estimate T = F + (the pass's splats), whose square is
// accumulated: pixel p's variance per pass is
//   V_p = (mean T^2 - (mean T)^2) n / (n - 1)
// over its n measured passes. It must be the whole pass's estimate: a light
// vertex near pixel p's visible point both splats to p (t = 1) and is merged
// there, so in vcm the splats and the merges of a pixel are correlated
// (positively, strongly: the per-sample moments of F and of the splats
// apart put vcm's variance at 0.78 of vc's on scene1, where at 48 spp it is
// 1.42 of it). A block's variance is the relative variance relMSE weighs
// (harness_metrics.cpp),
//   V = mean_p V_p / (m_p^2 + 0.01),   m_p = pixel p's mean vcm estimate,
// so that a block's bright pixels (scene5's luminaire seen in the glass) do
// not decide for its dark ones (the floor and its caustic seen through it);
// m_p comes from the same passes, which only the choice reads. The
// cost per pixel and pass is counted, not timed (images stay bit-identical
// for any thread count and reproducible from the seed):
//   C_vc  = c_ray (camera and shadow rays of the sample + light-path rays per path)
//   C_vcm = C_vc + c_query queries + c_photon photons visited + c_build stored / merging pixels
// (the map build amortised over the pixels that merge, so the choice is a
// fixed point found in a few sweeps). A block merges iff V_vcm C_vcm < V_vc C_vc,
// and the blocks' choice is kept only if the whole image gains by it:
//   mean_p V (choice) x mean_p C (choice) x (1 + kOwnCodeCost) < mean_p V_vc x mean_p C_vc,
// since merging in any block puts every pixel on vcm's own code (its light
// pass for all pixels), where without merges bdpt's renders them (vcm.h),
// and only if it gains on passes it was not chosen from: two-fold cross-
// validation, the measured passes 0-3 and 4-7, each fold's own choice of
// blocks judged by the other fold's moments, both gains above 1. Judged by
// the moments it was chosen from, a choice is biased toward a gain (the
// blocks whose merges' variance came out low are the ones it picks): on
// scene5 at 96 x 72 it chose 2-3 blocks in 2 of 4 atlas repeats predicting
// gains of 1.06 and 1.15, where those runs lost 0.83x against bdpt; the
// folds' gains were 0.78-0.96 on all four seeds (the sidecar's
// merge_choice_gain and merge_choice_cross_gain_first and _second).
// The merges are measured at the radius of pass kHorizon, not at the
// measured passes' own: a merge's
// variance grows as 1 / r_i^2, and the choice must hold for the run's late
// passes (measured at their own radius, scene2's mirror floor chose 12-14
// blocks of 30 and lost 0.5x to bdpt).
// The per-operation costs are in units of one ray (merge_choice.cpp: how
// they were measured).
//
// Unbiasedness: the choice is made after pass kFirst + kPasses - 1 from the passes
// already rendered and frozen; each later pass is an unbiased (in the
// connections; consistent in the merges) estimator whatever the flags are,
// because a path's weights use the flag of the pixel its film point lies in
// (vcm.h: the camera pixel for t >= 2 and merges, the landing pixel for t = 1)
// and with the flag off eta = 0 for every strategy of that path, so the
// weights of each path's strategies still sum to one.
//
// Correlation-aware MIS (Grittmann, Georgiev and Slusallek 2021) is vcm's
// camis key (vcm_mis.h's correlationRatios), off by default: measured against
// this choice in results/merge_weights (96 x 72, 4 s, scenes 1, 2, 3, 5) it
// leaves the variance per pass within 2% and costs 1-4% of the passes
// (0.96-1.02x the same variant without it, merge=first and merge=all); with
// merge=first it changes no weight on scene5 (behind the glass cam is the
// visible point's chance and light is smaller: c = 1). The choice here is
// 0.96-0.99x bdpt on all four, merges everywhere 0.36-1.03x; more light
// subpaths per pixel (vcm's light_subpaths, efficiency-aware MIS's global
// count) 0.78x (2) and 0.56x (4) on scene5.
//
// Modes: always (every block merges from the first pass), moments (the choice
// above), checker (blocks merge in a fixed checkerboard from the first pass:
// a test of the per-pixel MIS, not a rendering choice).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace tb {

class MergeChoice {
public:
    enum class Mode { Always, Moments, Checker };
    static constexpr int kBlock = 16;   // pixels per block side (variance_mis.h's)
    static constexpr int kFirst = 8;    // first pass that measures (vmis's scales are frozen by then)
    static constexpr int kPasses = 8;   // passes that measure (2048 samples per block)
    // The measured merges use the radius of pass kHorizon (a 4 s atlas run at
    // 96 x 72 renders 190-480 passes), whatever the run's spp: the choice is the
    // same for any budget (and for a short run on the safe side).
    static constexpr int kHorizon = 256;
    // Per pixel: sums of F_vcm, F_vc, the vcm splats, the vc splats; then
    // rays, range queries and photons visited.
    enum Slot { kCamVcm = 0, kCamVc = 1, kSplatVcm = 2, kSplatVc = 3, kRays = 4, kQueries = 5, kPhotons = 6, kPerPixel = 7 };

    static Mode parse(const std::string& s);  // throws std::invalid_argument naming the valid modes
    static const char* name(Mode m);

    void init(Mode mode, int width, int height, size_t firstSlot);
    Mode mode() const { return mode_; }
    size_t slots() const { return mode_ == Mode::Moments ? size_t(width_) * height_ * kPerPixel : 0; }
    // Whether the pass now starting measures (moments, passes kFirst .. kFirst + kPasses - 1).
    bool collecting() const { return mode_ == Mode::Moments && passesDone_ >= kFirst && passesDone_ < kFirst + kPasses; }
    // Film statistics slot `k` (Slot) of the pixel containing raster point (x, y).
    uint32_t slot(float x, float y, int k) const { return uint32_t(firstSlot_ + size_t(pixel(x, y)) * kPerPixel + k); }
    // Whether the pixel containing raster point (x, y) merges in the pass now
    // starting (in the measured passes: its vcm estimate, beside the image's vc one).
    bool merges(float x, float y) const { return merge_[size_t(block(x, y))] != 0; }
    // Whether any block merges (else no map is built and no query made).
    bool any() const { return merging_ > 0; }
    // After a pass: accumulate the pass's T^2 while measuring; after the last
    // measured pass (passesDone = kFirst + kPasses), choose.
    // lightRaysPerPath: rays of the light subpaths per path and pass;
    // storedPerPass: light vertices in the map per pass.
    void update(const std::vector<double>& stats, int64_t passesDone, double lightRaysPerPath, double storedPerPass);

    // Facts for the report.
    int64_t passesUsed() const { return std::clamp<int64_t>(passesDone_ - kFirst, 0, kPasses); }
    int blocks() const { return blocks_; }
    int blocksMerging() const { return merging_; }
    // The flags row by row ('1' merges), blocksX() per row.
    std::string map() const;
    int blocksX() const { return blocksX_; }
    // The choice's predicted gain (efficiency over the image against no
    // merging; 0: nothing to merge): from every measured pass, and each
    // fold's choice judged by the other fold (update()).
    double gain() const { return fullGain_; }
    double crossGain(int fold) const { return crossGain_[fold]; }

    // Cost of one operation in units of one ray (merge_choice.cpp).
    static const double kQueryCost, kPhotonCost, kBuildCost;
    // What merging anywhere adds to every pixel's cost, as a fraction (merge_choice.cpp).
    static const double kOwnCodeCost;

private:
    int block(float x, float y) const;
    int pixel(float x, float y) const;
    Mode mode_ = Mode::Always;
    int width_ = 0, height_ = 0, blocksX_ = 0, blocks_ = 0;
    size_t firstSlot_ = 0;
    int64_t passesDone_ = 0;
    int merging_ = 0;
    std::vector<uint8_t> merge_;  // per block
    // Per pixel: the vcm and vc sums after the last pass; per fold (measured
    // passes 0-3 and 4-7) sum T and sum T^2 of each.
    std::vector<double> lastVcm_, lastVc_;
    struct Fold {
        std::vector<double> sumVcm, sumVc, squaresVcm, squaresVc;
    };
    Fold fold_[2];
    double crossGain_[2] = {0, 0}, fullGain_ = 0;
};

}  // namespace tb
