#include "integrators/bidirectional/variance_mis.h"

#include <algorithm>

namespace tb {

void VarianceMis::init(int width, int height, int maxVertices) {
    width_ = width, height_ = height;
    blocksX_ = (width + kBlock - 1) / kBlock;
    blocks_ = blocksX_ * ((height + kBlock - 1) / kBlock);
    nMax_ = std::min(maxVertices, kMaxVertices);
    perBlock_ = nMax_ >= 3 ? offset(nMax_ + 1) : 0;
    passesDone_ = 0;
    blocksAdapted_ = 0;
    c_.assign(size_t(blocks_) * perBlock_ / 2, 1.0f);
    ready_.assign(size_t(blocks_) * (kMaxVertices + 1), 0);
}

int VarianceMis::block(float x, float y) const {
    const int px = std::clamp(int(x), 0, width_ - 1), py = std::clamp(int(y), 0, height_ - 1);
    return (py / kBlock) * blocksX_ + px / kBlock;
}

int64_t VarianceMis::slot(float x, float y, int n, int s, int k) const {
    if (n < 3 || n > nMax_) return -1;
    return int64_t(block(x, y)) * perBlock_ + offset(n) + 2 * s + k;
}

void VarianceMis::update(const std::vector<double>& stats, int64_t passesDone) {
    if (passesDone_ >= kPasses || stats.size() < slots()) return;  // frozen
    passesDone_ = passesDone;
    if (passesDone < kFirstUse) return;
    blocksAdapted_ = 0;
    for (int b = 0; b < blocks_; ++b) {
        const int bx = (b % blocksX_) * kBlock, by = (b / blocksX_) * kBlock;
        const double pixels = double(std::min(kBlock, width_ - bx)) * std::min(kBlock, height_ - by);
        const double N = pixels * double(passesDone);  // camera samples in the block
        bool any = false;
        for (int n = 3; n <= nMax_; ++n) {
            const double* sum = stats.data() + size_t(b) * perBlock_ + offset(n);
            float* c = c_.data() + (size_t(b) * perBlock_ + offset(n)) / 2;
            bool seen = false;
            for (int s = 0; s < n; ++s) {
                c[s] = 1;  // t = 1, and a camera strategy not seen yet: the heuristic's own weight
                if (s == n - 1 || !(sum[2 * s] > 0)) continue;
                const double m1 = sum[2 * s] / N, m2 = sum[2 * s + 1] / N;
                const double V = std::max(m2 - m1 * m1, 0.0);
                c[s] = float(m2 / std::max(V, 1e-6 * m2));  // kappa_s in [1, 1e6]
                seen = true;
            }
            ready_[size_t(b) * (kMaxVertices + 1) + n] = seen;
            any |= seen;
        }
        blocksAdapted_ += any;
    }
}

const float* VarianceMis::scales(float x, float y, int n) const {
    if (n < 3 || n > nMax_ || passesDone_ < kFirstUse) return nullptr;
    const int b = block(x, y);
    if (!ready_[size_t(b) * (kMaxVertices + 1) + n]) return nullptr;
    return c_.data() + (size_t(b) * perBlock_ + offset(n)) / 2;
}

}  // namespace tb
