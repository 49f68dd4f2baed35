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

// SplitMix64 (Steele et al. 2014) started at a hash of the sample's
// coordinates: the state is a counter, each output its mixed value (passes
// BigCrush). One 64-bit output gives two 24-bit uniforms.
class Rng {
public:
    Rng(uint64_t seed, uint64_t stream, uint64_t index)
        : state_(mix64(mix64(seed ^ 0x9e3779b97f4a7c15ull) ^ mix64(stream + 0x632be59bd9b4e019ull) ^
                       (index * 0xd1b54a32d192ed03ull))) {}
    uint64_t next64() { return mix64(state_ += 0x9e3779b97f4a7c15ull); }
    // Uniform in [0, 1): 24 random bits, so the value is exactly representable.
    float uniform() {
        if (spare_) {
            spare_ = false;
            return float(bits_ >> 40) * 0x1p-24f;
        }
        bits_ = next64();
        spare_ = true;
        return float((bits_ >> 8) & 0xffffffu) * 0x1p-24f;
    }

private:
    uint64_t state_;
    uint64_t bits_ = 0;
    bool spare_ = false;
};

}  // namespace tb
