#include "integrators/mcmc/primary_samples.h"

#include <cmath>

#include "core/sampling/sampling.h"

namespace tb {

PrimarySamples::PrimarySamples(uint64_t seed, uint64_t stream, float smallStep)
    : seed_(seed), stream_(stream), rng_(seed, stream, 0), s2_(smallStep), s1_(smallStep / 16) {}

void PrimarySamples::startIteration(bool largeStep) {
    ++iteration_, ++proposals_;
    largeStep_ = largeStep;
    touched_.clear();
}

void PrimarySamples::accept() {
    if (largeStep_) lastLargeStep_ = iteration_;
}

void PrimarySamples::reject() {
    for (int i : touched_) {
        Entry& e = entries_[size_t(i)];
        e.value = e.backup;
        e.modified = e.modifiedBackup;
    }
    touched_.clear();
    --iteration_;
}

int PrimarySamples::slotIndex(int dim) const {
    if (dim >= 0 && dim < kSlotsPerHalf) return dim;
    if (dim >= dims::kLightSubpath && dim < dims::kLightSubpath + kSlotsPerHalf) return kSlotsPerHalf + dim - dims::kLightSubpath;
    if (dim == kChoiceDim) return 2 * kSlotsPerHalf;
    return -1;
}

namespace {
// 2^-x for x in [0, 4]: the integer part from a table, the fraction by a cubic
// (relative error 1e-4). The step's law only has to be symmetric; its
// variance (smallSteps' normal) is Kelemen's to that error.
inline float exp2Neg(float x) {
    static constexpr float kPow[5] = {1.0f, 0.5f, 0.25f, 0.125f, 0.0625f};
    const int i = std::min(int(x), 4);
    const float f = x - float(i);
    const float p = 1.0f + f * (-0.6930321f + f * (0.2373802f + f * (-0.0443474f)));
    return p * kPow[i];
}
}  // namespace

float PrimarySamples::smallSteps(float v, int64_t steps) {
    if (steps > 8) {
        // Sum of `steps` i.i.d. symmetric steps of variance s2^2 (1 - (s1/s2)^2) / (2 log(s2/s1)):
        // one normal (Box-Muller) of that variance.
        const float sigma = s2_ * std::sqrt(float(steps) * (1 - (s1_ / s2_) * (s1_ / s2_)) / (2 * std::log(s2_ / s1_)));
        const float u1 = 1 - rng_.uniform(), u2 = rng_.uniform();
        float x = v + sigma * std::sqrt(-2 * std::log(u1)) * std::cos(2 * kPi * u2);
        x -= std::floor(x);
        return x < 1.0f ? x : 0.0f;
    }
    for (int64_t k = 0; k < steps; ++k) {
        // Kelemen et al. 2002, eq. 9: dv = s2 exp(-log(s2 / s1) u) = s2 16^-u, the sign from the same draw.
        const float u = rng_.uniform();
        const float m = u < 0.5f ? 2 * u : 2 * u - 1;
        const float dv = s2_ * exp2Neg(4 * m);
        v += u < 0.5f ? dv : -dv;
        v = v >= 1.0f ? v - 1.0f : v < 0.0f ? v + 1.0f : v;  // |dv| <= s2 <= 1/2
        v = v < 1.0f ? v : 0.0f;
    }
    return v;
}

float PrimarySamples::entry(int index) {
    if (size_t(index) >= entries_.size()) entries_.resize(size_t(index) + 1);
    Entry& e = entries_[size_t(index)];
    if (e.modified == iteration_) return e.value;
    // A large step accepted since this entry was last read: its value then was fresh.
    if (e.modified < lastLargeStep_) {
        e.value = rng_.uniform();
        e.modified = lastLargeStep_;
    }
    e.backup = e.value;
    e.modifiedBackup = e.modified;
    e.value = largeStep_ ? rng_.uniform() : smallSteps(e.value, iteration_ - e.modified);
    e.modified = iteration_;
    touched_.push_back(index);
    return e.value;
}

void PrimarySamples::placeFilm(int px, int py, int width, int height) {
    const int i = 2 * slotIndex(dims::kFilm);
    const float x = entry(i), y = entry(i + 1);
    entries_[size_t(i)].value = std::min((float(px) + x) / float(width), 0x1.fffffep-1f);
    entries_[size_t(i + 1)].value = std::min((float(py) + y) / float(height), 0x1.fffffep-1f);
}

float PrimarySamples::get1D(int dim) {
    const int i = slotIndex(dim);
    if (i < 0) return rng_.uniform();
    if (dim == dims::kFilm && width_ != 0) return get2D(dim).x;
    return entry(2 * i);
}

Vec2 PrimarySamples::get2D(int dim) {
    const int i = slotIndex(dim);
    if (i < 0) return {rng_.uniform(), rng_.uniform()};
    const Vec2 v{entry(2 * i), entry(2 * i + 1)};
    if (dim != dims::kFilm || width_ == 0) return v;
    const float x = v.x * float(width_), y = v.y * float(height_);
    pixelX_ = std::min(int(x), width_ - 1), pixelY_ = std::min(int(y), height_ - 1);
    constexpr float kBelowOne = 0x1.fffffep-1f;
    return {std::min(x - float(pixelX_), kBelowOne), std::min(y - float(pixelY_), kBelowOne)};
}

}  // namespace tb
