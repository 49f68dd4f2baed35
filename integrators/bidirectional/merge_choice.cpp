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
    for (auto* v : {&lastVcm_, &lastVc_, &squaresVcm_, &squaresVc_}) v->assign(pixels, 0.0);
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

void MergeChoice::update(const std::vector<double>& stats, int64_t passesDone, double lightRaysPerPath,
                         double storedPerPass) {
    if (mode_ != Mode::Moments || passesDone_ >= kFirst + kPasses || stats.size() < firstSlot_ + slots()) return;  // frozen
    passesDone_ = passesDone;
    if (passesDone >= kFirst && passesDone < kFirst + kPasses) std::fill(merge_.begin(), merge_.end(), uint8_t(1));  // the measured passes merge everywhere
    merging_ = int(std::count(merge_.begin(), merge_.end(), uint8_t(1)));
    if (passesDone <= kFirst) return;  // nothing measured yet
    // The pass just rendered: its pixel estimates T, from the sums' growth.
    for (size_t p = 0; p < lastVcm_.size(); ++p) {
        const double* s = stats.data() + firstSlot_ + p * kPerPixel;
        const double vcm = s[kCamVcm] + s[kSplatVcm], vc = s[kCamVc] + s[kSplatVc];
        squaresVcm_[p] += (vcm - lastVcm_[p]) * (vcm - lastVcm_[p]);
        squaresVc_[p] += (vc - lastVc_[p]) * (vc - lastVc_[p]);
        lastVcm_[p] = vcm, lastVc_[p] = vc;
    }
    if (passesDone < kFirst + kPasses) return;
    // Per block, mean over its pixels per pass: relative variances and costs (merging's without the build).
    const size_t nb = size_t(blocks_);
    std::vector<double> vVcm(nb), vVc(nb), cVc(nb), cVcm(nb), pixels(nb);
    const double n = double(passesDone - kFirst);  // passes measured
    for (int py = 0; py < height_; ++py)
        for (int px = 0; px < width_; ++px) {
            const size_t b = size_t(block(float(px), float(py)));
            const size_t p = size_t(py) * width_ + px;
            const double* s = stats.data() + firstSlot_ + p * kPerPixel;
            const double m = lastVcm_[p] / n;  // m_p
            const double omega = 1 / (m * m + 0.01);
            auto variance = [&](double sum, double squares) {
                const double m1 = sum / n;
                return omega * std::max(squares / n - m1 * m1, 0.0) * n / (n - 1);
            };
            vVcm[b] += variance(lastVcm_[p], squaresVcm_[p]);
            vVc[b] += variance(lastVc_[p], squaresVc_[p]);
            cVc[b] += s[kRays] / n + lightRaysPerPath;
            cVcm[b] += s[kRays] / n + lightRaysPerPath + kQueryCost * s[kQueries] / n + kPhotonCost * s[kPhotons] / n;
            pixels[b] += 1;
        }
    for (size_t b = 0; b < nb; ++b) vVcm[b] /= pixels[b], vVc[b] /= pixels[b], cVc[b] /= pixels[b], cVcm[b] /= pixels[b];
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
    // The image as a whole: merging anywhere puts every pixel on vcm's own
    // code (its light pass; kOwnCodeCost), where no merging leaves them all to
    // bdpt's. Keep the blocks' choice only if it beats no merging in relMSE
    // over the image times its cost (pixel-weighted means of the blocks').
    double vChoice = 0, cChoice = 0, vNone = 0, cNone = 0, all = 0, mergingPixels = 0;
    for (size_t b = 0; b < nb; ++b) mergingPixels += merge_[b] ? pixels[b] : 0.0;
    for (size_t b = 0; b < nb; ++b) {
        vChoice += pixels[b] * (merge_[b] ? vVcm[b] : vVc[b]);
        cChoice += pixels[b] * (merge_[b] ? cVcm[b] + build / mergingPixels : cVc[b]);
        vNone += pixels[b] * vVc[b];
        cNone += pixels[b] * cVc[b];
        all += pixels[b];
    }
    if (mergingPixels > 0 && (vChoice / all) * (cChoice / all) * (1 + kOwnCodeCost) >= (vNone / all) * (cNone / all))
        std::fill(merge_.begin(), merge_.end(), uint8_t(0));
    merging_ = int(std::count(merge_.begin(), merge_.end(), uint8_t(1)));
}

}  // namespace tb
