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
// vcm's own code against bdpt's at equal spp without merges (mode=vc, 96 x 72,
// 96 spp, wall time: 1.20x bdpt's on scene5, 1.24x on scene1; 1.05x on
// cloud.geom, where tracking dominates; its light pass, the per-pixel copy of
// its light subpath and the recursion's sums): 0.2 of a pass.
const double MergeChoice::kOwnCodeCost = 0.2;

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
    // moments: no block merges until the measured passes (update()), where every one does.
    merge_.assign(size_t(blocks_), mode == Mode::Moments ? 0 : 1);
    if (mode == Mode::Checker)
        for (int b = 0; b < blocks_; ++b) merge_[size_t(b)] = ((b % blocksX_) + (b / blocksX_)) % 2 == 0;
    merging_ = int(std::count(merge_.begin(), merge_.end(), uint8_t(1)));
    const size_t pixels = mode == Mode::Moments ? size_t(width) * height : 0;
    for (auto* v : {&lastVcm_, &lastVc_}) v->assign(pixels, 0.0);
    for (Fold& f : fold_)
        for (auto* v : {&f.sumVcm, &f.sumVc, &f.squaresVcm, &f.squaresVc}) v->assign(pixels, 0.0);
    crossGain_[0] = crossGain_[1] = fullGain_ = 0;
}

std::string MergeChoice::map() const {
    std::string m;
    for (uint8_t f : merge_) m += f ? '1' : '0';
    return m;
}

int MergeChoice::pixel(float x, float y) const {
    return std::clamp(int(y), 0, height_ - 1) * width_ + std::clamp(int(x), 0, width_ - 1);
}

int MergeChoice::block(float x, float y) const {
    const int px = std::clamp(int(x), 0, width_ - 1), py = std::clamp(int(y), 0, height_ - 1);
    return (py / kBlock) * blocksX_ + px / kBlock;
}

namespace {

// Per block (pixel-weighted means): relative variances of vcm and vc, their counted costs (merging's without the build).
struct BlockMoments {
    std::vector<double> vVcm, vVc, cVc, cVcm, pixels;
};

}  // namespace

void MergeChoice::update(const std::vector<double>& stats, int64_t passesDone, double lightRaysPerPath,
                         double storedPerPass) {
    if (mode_ != Mode::Moments || passesDone_ >= kFirst + kPasses || stats.size() < firstSlot_ + slots()) return;  // frozen
    passesDone_ = passesDone;
    if (passesDone >= kFirst && passesDone < kFirst + kPasses) std::fill(merge_.begin(), merge_.end(), uint8_t(1));  // the measured passes merge everywhere
    merging_ = int(std::count(merge_.begin(), merge_.end(), uint8_t(1)));
    if (passesDone <= kFirst) return;  // nothing measured yet
    // The pass just rendered: its pixel estimates T, from the sums' growth,
    // into its fold's sums and squares: measured passes 0-3 and 4-7 (with
    // sobol each fold is an aligned block of 4 samples, stratified as a whole;
    // every other pass would put a fold's film points in one half of the pixel).
    const int fold = passesDone - 1 - kFirst < kPasses / 2 ? 0 : 1;
    for (size_t p = 0; p < lastVcm_.size(); ++p) {
        const double* s = stats.data() + firstSlot_ + p * kPerPixel;
        const double vcm = s[kCamVcm] + s[kSplatVcm], vc = s[kCamVc] + s[kSplatVc];
        const double tVcm = vcm - lastVcm_[p], tVc = vc - lastVc_[p];
        fold_[fold].sumVcm[p] += tVcm, fold_[fold].squaresVcm[p] += tVcm * tVcm;
        fold_[fold].sumVc[p] += tVc, fold_[fold].squaresVc[p] += tVc * tVc;
        lastVcm_[p] = vcm, lastVc_[p] = vc;
    }
    if (passesDone < kFirst + kPasses) return;
    const size_t nb = size_t(blocks_);
    const double n = double(passesDone - kFirst);  // passes measured
    // Block moments from the passes of `folds` (1: fold 0, 2: fold 1, 3: both).
    auto moments = [&](int folds) {
        BlockMoments bm;
        for (auto* v : {&bm.vVcm, &bm.vVc, &bm.cVc, &bm.cVcm, &bm.pixels}) v->assign(nb, 0.0);
        for (int py = 0; py < height_; ++py)
            for (int px = 0; px < width_; ++px) {
                const size_t b = size_t(block(float(px), float(py)));
                const size_t p = size_t(py) * width_ + px;
                const double* s = stats.data() + firstSlot_ + p * kPerPixel;
                const double m = lastVcm_[p] / n;  // m_p, from every measured pass
                const double omega = 1 / (m * m + 0.01);
                double k = 0, sumVcm = 0, sqVcm = 0, sumVc = 0, sqVc = 0;
                for (int f = 0; f < 2; ++f)
                    if (folds & (1 << f)) {
                        k += f == 0 ? std::min(n, double(kPasses / 2)) : n - kPasses / 2;  // passes in fold f
                        sumVcm += fold_[f].sumVcm[p], sqVcm += fold_[f].squaresVcm[p];
                        sumVc += fold_[f].sumVc[p], sqVc += fold_[f].squaresVc[p];
                    }
                auto variance = [&](double sum, double squares) {
                    const double m1 = sum / k;
                    return omega * std::max(squares / k - m1 * m1, 0.0) * k / (k - 1);
                };
                bm.vVcm[b] += variance(sumVcm, sqVcm);
                bm.vVc[b] += variance(sumVc, sqVc);
                bm.cVc[b] += s[kRays] / n + lightRaysPerPath;
                bm.cVcm[b] += s[kRays] / n + lightRaysPerPath + kQueryCost * s[kQueries] / n + kPhotonCost * s[kPhotons] / n;
                bm.pixels[b] += 1;
            }
        for (size_t b = 0; b < nb; ++b)
            bm.vVcm[b] /= bm.pixels[b], bm.vVc[b] /= bm.pixels[b], bm.cVc[b] /= bm.pixels[b], bm.cVcm[b] /= bm.pixels[b];
        return bm;
    };
    const double build = kBuildCost * storedPerPass;
    // The blocks whose merges pay: a fixed point of the amortised build, from
    // every block merging (a block's share is the build over the pixels that
    // would merge with it).
    auto choose = [&](const BlockMoments& bm) {
        std::vector<uint8_t> flags(nb, 1);
        for (int sweep = 0; sweep < 16; ++sweep) {
            double mergingPixels = 0;
            for (size_t b = 0; b < nb; ++b) mergingPixels += flags[b] ? bm.pixels[b] : 0.0;
            bool changed = false;
            for (size_t b = 0; b < nb; ++b) {
                const double others = mergingPixels - (flags[b] ? bm.pixels[b] : 0.0);
                const double cost = bm.cVcm[b] + build / (others + bm.pixels[b]);
                const uint8_t m = bm.vVcm[b] * cost < bm.vVc[b] * bm.cVc[b];
                changed |= m != flags[b];
                flags[b] = m;
            }
            if (!changed) break;
        }
        return flags;
    };
    // The image as a whole under `flags`, judged by `bm`: merging anywhere puts
    // every pixel on vcm's own code (its light pass; kOwnCodeCost), where no
    // merging leaves them all to bdpt's. The gain of relMSE over the image
    // times its cost (pixel-weighted means of the blocks') against no merging
    // (0 where nothing merges).
    auto gain = [&](const std::vector<uint8_t>& flags, const BlockMoments& bm) {
        double vChoice = 0, cChoice = 0, vNone = 0, cNone = 0, mergingPixels = 0;
        for (size_t b = 0; b < nb; ++b) mergingPixels += flags[b] ? bm.pixels[b] : 0.0;
        if (mergingPixels == 0) return 0.0;
        for (size_t b = 0; b < nb; ++b) {
            vChoice += bm.pixels[b] * (flags[b] ? bm.vVcm[b] : bm.vVc[b]);
            cChoice += bm.pixels[b] * (flags[b] ? bm.cVcm[b] + build / mergingPixels : bm.cVc[b]);
            vNone += bm.pixels[b] * bm.vVc[b];
            cNone += bm.pixels[b] * bm.cVc[b];
        }
        return (vNone * cNone) / (vChoice * cChoice * (1 + kOwnCodeCost));
    };
    // Where to merge: from every measured pass. Whether to merge at all: only
    // if the choice pays on passes it was not made from (two-fold cross-
    // validation: each fold's choice judged by the other fold's moments). A
    // choice judged by the moments it was made from is biased toward a gain
    // (the blocks whose merges' variance came out low are the ones chosen):
    // on scene5 it merged 2-3 blocks in 2 of 4 atlas repeats, predicting a gain
    // that cost 0.83x in efficiency.
    const BlockMoments all = moments(3), f0 = moments(1), f1 = moments(2);
    merge_ = choose(all);
    crossGain_[0] = gain(choose(f0), f1);
    crossGain_[1] = gain(choose(f1), f0);
    fullGain_ = gain(merge_, all);
    if (!(fullGain_ > 1 && crossGain_[0] > 1 && crossGain_[1] > 1)) std::fill(merge_.begin(), merge_.end(), uint8_t(0));
    merging_ = int(std::count(merge_.begin(), merge_.end(), uint8_t(1)));
}

}  // namespace tb
