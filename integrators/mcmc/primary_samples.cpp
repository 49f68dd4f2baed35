#include "integrators/mcmc/primary_samples.h"

#include <cmath>

#include "core/sampling/sampling.h"

namespace tb {

PrimarySamples::PrimarySamples(uint64_t seed, uint64_t stream, float smallStep)
    : seed_(seed), stream_(stream), rng_(seed, stream, 0), s2_(smallStep), s1_(smallStep / 16) {}

void PrimarySamples::startIteration(bool largeStep) {
    ++iteration_;
    largeStep_ = largeStep;
    touched_.clear();
}

void PrimarySamples::accept() {
    if (largeStep_) lastLargeStep_ = iteration_;
}

void PrimarySamples::reject() {
    for (int i : touched_) {
        Slot& s = slots_[size_t(i)];
        s.value = s.backup;
        s.modified = s.modifiedBackup;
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

Vec2 PrimarySamples::smallSteps(Vec2 v, int64_t steps) {
    auto wrap = [](float x) {
        x -= std::floor(x);
        return x < 1.0f ? x : 0.0f;
    };
    if (steps > 8) {
        // Sum of `steps` i.i.d. symmetric steps of variance s2^2 (1 - (s1/s2)^2) / (2 log(s2/s1)).
        const float logRatio = std::log(s2_ / s1_);
        const float sigma = s2_ * std::sqrt(float(steps) * (1 - (s1_ / s2_) * (s1_ / s2_)) / (2 * logRatio));
        // Box-Muller: two normals from two uniforms.
        const float u1 = 1 - rng_.uniform(), u2 = rng_.uniform();
        const float r = std::sqrt(-2 * std::log(u1));
        return {wrap(v.x + sigma * r * std::cos(2 * kPi * u2)), wrap(v.y + sigma * r * std::sin(2 * kPi * u2))};
    }
    const float logRatio = std::log(s2_ / s1_);
    for (int64_t k = 0; k < steps; ++k)
        for (float* c : {&v.x, &v.y}) {
            // Kelemen et al. 2002, eq. 9: dv = s2 exp(-log(s2 / s1) u), sign by a second draw.
            const float u = rng_.uniform();
            const float dv = s2_ * std::exp(-logRatio * rng_.uniform());
            *c = wrap(*c + (u < 0.5f ? dv : -dv));
        }
    return v;
}

void PrimarySamples::ensureReady(Slot& s, int index) {
    if (s.modified == iteration_) return;
    // A large step accepted since this slot was last read: its value then was fresh.
    if (s.modified < lastLargeStep_) {
        s.value = {rng_.uniform(), rng_.uniform()};
        s.modified = lastLargeStep_;
    }
    s.backup = s.value;
    s.modifiedBackup = s.modified;
    if (largeStep_) s.value = {rng_.uniform(), rng_.uniform()};
    else s.value = smallSteps(s.value, iteration_ - s.modified);
    s.modified = iteration_;
    touched_.push_back(index);
}

void PrimarySamples::placeFilm(int px, int py, int width, int height) {
    const int i = slotIndex(dims::kFilm);
    if (size_t(i) >= slots_.size()) slots_.resize(size_t(i) + 1);
    Slot& s = slots_[size_t(i)];
    ensureReady(s, i);
    s.value = {std::min((float(px) + s.value.x) / float(width), 0x1.fffffep-1f),
               std::min((float(py) + s.value.y) / float(height), 0x1.fffffep-1f)};
}

Vec2 PrimarySamples::get2D(int dim) {
    const int i = slotIndex(dim);
    if (i < 0) return {rng_.uniform(), rng_.uniform()};
    if (size_t(i) >= slots_.size()) slots_.resize(size_t(i) + 1);
    Slot& s = slots_[size_t(i)];
    ensureReady(s, i);
    if (dim != dims::kFilm || width_ == 0) return s.value;
    const float x = s.value.x * float(width_), y = s.value.y * float(height_);
    pixelX_ = std::min(int(x), width_ - 1), pixelY_ = std::min(int(y), height_ - 1);
    constexpr float kBelowOne = 0x1.fffffep-1f;
    return {std::min(x - float(pixelX_), kBelowOne), std::min(y - float(pixelY_), kBelowOne)};
}

}  // namespace tb
