// Counter-based randomness: the generator for one sample is a hash of
// (seed, stream, index), e.g. (seed, pixel, sample) or (seed, pass, photon),
// so an image does not depend on thread count or scheduling order.
#pragma once

#include <cstdint>

namespace tb {

// SplitMix64 finaliser (Steele et al. 2014): a strong 64-bit mixing function.
constexpr uint64_t mix64(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

// PCG32 (O'Neill 2014), seeded from a hash of the sample's coordinates.
class Rng {
public:
    Rng(uint64_t seed, uint64_t stream, uint64_t index) {
        const uint64_t h = mix64(mix64(seed ^ 0x9e3779b97f4a7c15ull) ^ mix64(stream + 0x632be59bd9b4e019ull)
                                 ^ (index * 0xd1b54a32d192ed03ull));
        inc_ = (mix64(h ^ 0xda942042e4dd58b5ull) << 1u) | 1u;
        state_ = 0;
        next();
        state_ += h;
        next();
    }
    uint32_t next() {
        const uint64_t old = state_;
        state_ = old * 6364136223846793005ull + inc_;
        const auto xorshifted = static_cast<uint32_t>(((old >> 18u) ^ old) >> 27u);
        const auto rot = static_cast<uint32_t>(old >> 59u);
        return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
    }
    // Uniform in [0, 1): 24 random bits so the result is exactly representable.
    float uniform() { return static_cast<float>(next() >> 8) * 0x1p-24f; }

private:
    uint64_t state_ = 0, inc_ = 1;
};

}  // namespace tb
