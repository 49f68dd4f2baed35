#include "integrators/bidirectional/merge_choice.h"

#include <algorithm>
#include <stdexcept>

namespace tb {

// Costs in rays, measured once from vcm's own timers in the sidecar (one run
// each, 1 thread, 96 x 72, 5 bounces, 64 passes, merge=first, noisy shared
// machine): a ray of the camera side (seconds_camera_paths_and_connections
// over camera + shadow rays, weights included) took 142 ns on scene1, a
// light-path ray 140 ns: the unit. Merging took 395 ns per query on scene1
// (1.30 merges per query) and 324 ns on scene5 (0.93): a + 1.30 b = 395,
// a + 0.93 b = 324 gives a query 145 ns and a photon 192 ns (~1.0 and ~1.4
// rays; here per photon within the radius, before the normal test). The
// build took 25 ns (scene1) and 46 ns (scene5) per stored vertex (~0.25 ray).
const double MergeChoice::kQueryCost = 1.0;
const double MergeChoice::kPhotonCost = 1.4;
const double MergeChoice::kBuildCost = 0.25;

MergeChoice::Mode MergeChoice::parse(const std::string& s) {
    if (s == "always") return Mode::Always;
    if (s == "moments") return Mode::Moments;
    if (s == "checker") return Mode::Checker;
    throw std::invalid_argument("merge_choice '" + s + "' (valid: always, moments, checker)");
}

const char* MergeChoice::name(Mode m) {
    return m == Mode::Always ? "always" : m == Mode::Moments ? "moments" : "checker";
}

void MergeChoice::init(Mode mode, int width, int height, size_t firstSlot) {
    mode_ = mode;
    width_ = width, height_ = height;
    blocksX_ = (width + kBlock - 1) / kBlock;
    blocks_ = blocksX_ * ((height + kBlock - 1) / kBlock);
    firstSlot_ = firstSlot;
    passesDone_ = 0;
    merge_.assign(size_t(blocks_), 1);
    if (mode == Mode::Checker)
        for (int b = 0; b < blocks_; ++b) merge_[size_t(b)] = ((b % blocksX_) + (b / blocksX_)) % 2 == 0;
    merging_ = int(std::count(merge_.begin(), merge_.end(), uint8_t(1)));
}

int MergeChoice::block(float x, float y) const {
    const int px = std::clamp(int(x), 0, width_ - 1), py = std::clamp(int(y), 0, height_ - 1);
    return (py / kBlock) * blocksX_ + px / kBlock;
}

void MergeChoice::update(const std::vector<double>& stats, int64_t passesDone, double lightRaysPerPath,
                         double storedPerPass) {
    if (mode_ != Mode::Moments || passesDone_ >= kPasses || stats.size() < firstSlot_ + slots()) return;  // frozen
    passesDone_ = passesDone;
    if (passesDone < kPasses) return;
    // Per block and pixel and pass: variances and costs (merging's without the build).
    const size_t nb = size_t(blocks_);
    std::vector<double> vVcm(nb), vVc(nb), cVc(nb), cVcm(nb), pixels(nb);
    for (int b = 0; b < blocks_; ++b) {
        const int bx = (b % blocksX_) * kBlock, by = (b / blocksX_) * kBlock;
        pixels[size_t(b)] = double(std::min(kBlock, width_ - bx)) * std::min(kBlock, height_ - by);
        const double N = pixels[size_t(b)] * double(passesDone);  // camera samples in the block
        const double* s = stats.data() + firstSlot_ + size_t(b) * kPerBlock;
        auto variance = [&](int cam, int splat) {
            const double m1 = s[cam] / N, m2 = s[cam + 1] / N;
            return std::max(m2 - m1 * m1, 0.0) + s[splat + 1] / N;
        };
        vVcm[size_t(b)] = variance(kCamVcm, kSplatVcm);
        vVc[size_t(b)] = variance(kCamVc, kSplatVc);
        cVc[size_t(b)] = s[kRays] / N + lightRaysPerPath;
        cVcm[size_t(b)] = cVc[size_t(b)] + kQueryCost * s[kQueries] / N + kPhotonCost * s[kPhotons] / N;
    }
    // Fixed point of the amortised build, from every block merging: a block's
    // share is the build over the pixels that would merge with it.
    const double build = kBuildCost * storedPerPass;
    for (int sweep = 0; sweep < 16; ++sweep) {
        double mergingPixels = 0;
        for (int b = 0; b < blocks_; ++b) mergingPixels += merge_[size_t(b)] ? pixels[size_t(b)] : 0.0;
        bool changed = false;
        for (int b = 0; b < blocks_; ++b) {
            const double others = mergingPixels - (merge_[size_t(b)] ? pixels[size_t(b)] : 0.0);
            const double cost = cVcm[size_t(b)] + build / (others + pixels[size_t(b)]);
            const uint8_t m = vVcm[size_t(b)] * cost < vVc[size_t(b)] * cVc[size_t(b)];
            changed |= m != merge_[size_t(b)];
            merge_[size_t(b)] = m;
        }
        if (!changed) break;
    }
    merging_ = int(std::count(merge_.begin(), merge_.end(), uint8_t(1)));
}

}  // namespace tb
