// Primary sample space (Kelemen, Szirmay-Kalos, Antal and Csonka 2002, "A
// simple and robust mutation strategy for the Metropolis light transport
// algorithm"): a path is a function of an infinite vector of uniform numbers,
// and a Markov chain moves that vector. PrimarySamples is one chain's vector,
// served through the Sampler's dimension layout (core/sampling/sampler.h), so
// that pt's and bdpt's path samplers run on it unchanged:
//   - each layout dimension is one 2-D slot (a 1-D draw takes its x, and only
//     x is moved and stored for it: each coordinate is its own entry); camera
//     dimensions 0 .. kSlotsPerHalf - 1 and light-subpath ones kLightSubpath +
//     0 .. kSlotsPerHalf - 1 are in the state, and so is kChoiceDim (mmlt's
//     strategy); any other dimension is drawn fresh per proposal (unbounded
//     tracking draws too, through the Sampler's rng());
//   - a proposal is a large step (every slot uniform afresh, with probability
//     pLarge) or a small step (every slot moved by Kelemen's exponential
//     perturbation, s2 exp(-log(s2 / s1) u) with a random sign, s1 = s2 / 16,
//     wrapped into [0, 1));
//   - slots are brought up to date lazily when read, as pbrt-v3's MLTSampler
//     does: a slot last moved k iterations ago takes the k small steps it
//     missed (k > 8: one normal step of the same variance, k s2^2 (1 - 1/256)
//     / (2 log 16), the sum's limit), or its large step's fresh value;
//   - accept() keeps the proposal, reject() restores every slot it changed.
// The film slot (kFilm) is the raster position over the whole image; for an
// integrator that takes (pixel, offset), setFilmPixels makes get2D(kFilm)
// return the offset within the pixel and filmPixel() the pixel.
#pragma once

#include <cstdint>
#include <vector>

#include "core/sampling/rng.h"
#include "core/sampling/sampler.h"

namespace tb {

class PrimarySamples final : public SampleSource {
public:
    static constexpr int kSlotsPerHalf = 2 + dims::kPerBounce * 68;  // up to 66 path vertices
    static constexpr int kChoiceDim = dims::kTableSize;             // one extra slot (mmlt's strategy)

    // smallStep: s2; the chain's own numbers come from Rng(seed, stream, 0).
    PrimarySamples(uint64_t seed, uint64_t stream, float smallStep);
    // A new stream for the chain's own numbers from here on (chains started
    // from one bootstrap path diverge).
    void reseed(uint64_t seed, uint64_t stream) { rng_ = Rng(seed, stream, 1); }

    // Begins proposal `iteration() + 1`: a large step or a small one.
    void startIteration(bool largeStep);
    void accept();
    void reject();
    int64_t iteration() const { return iteration_; }
    bool largeStep() const { return largeStep_; }
    // A uniform number of the chain's own (acceptance, step kind), not in the state.
    float uniform() { return rng_.uniform(); }
    // The Rng for the current proposal's unbounded draws (a Sampler's rng()),
    // fresh for every proposal: keyed by a count of proposals, which reject()
    // does not take back. (Keyed by the iteration, the draws of a rejected
    // proposal came again with the next: a tracking estimate that made its
    // path dim was proposed again and again, and b came out 5% dark in the
    // medium furnace.)
    Rng proposalRng() const { return Rng(seed_, stream_ ^ 0xa0761d6478bd642full, uint64_t(proposals_)); }

    Vec2 get2D(int dim) override;
    float get1D(int dim) override;  // the slot's first coordinate alone (the second stays as it was)

    void setFilmPixels(int width, int height) { width_ = width, height_ = height; }
    // In the current proposal, the film slot's value moved into pixel (px, py)
    // of a width x height film, keeping its offset: a bootstrap stratified by pixel.
    void placeFilm(int px, int py, int width, int height);
    // With setFilmPixels: the pixel of the film slot (x, y), read after get2D(kFilm).
    int filmPixelX() const { return pixelX_; }
    int filmPixelY() const { return pixelY_; }

private:
    // One coordinate of a slot (entry 2 slot + k), moved lazily on its own.
    struct Entry {
        float value = 0, backup = 0;
        int64_t modified = -1, modifiedBackup = -1;  // iteration that last set the value
    };
    int slotIndex(int dim) const;
    float entry(int index);
    float smallSteps(float v, int64_t steps);

    uint64_t seed_, stream_;
    Rng rng_;
    float s2_, s1_;
    int64_t iteration_ = 0, lastLargeStep_ = 0, proposals_ = 0;
    bool largeStep_ = true;
    std::vector<Entry> entries_;
    std::vector<int> touched_;  // entries changed by the current proposal
    int width_ = 0, height_ = 0, pixelX_ = 0, pixelY_ = 0;
};

}  // namespace tb
