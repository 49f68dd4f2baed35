// Samplers: the numbers of one pixel sample, by dimension. The driver builds
// one Sampler per (pixel, sample index); integrators ask for 1-D and 2-D draws
// at fixed dimensions (the layout below), so that paths that diverge (Russian
// roulette, different lobes, a medium vertex instead of a surface) stay
// aligned dimension by dimension across the samples of a pixel.
//
// Kinds (a switch per draw, no virtual call):
//   independent  Rng(seed, pixel, index) drawn in call order; dimensions are
//                ignored, so images are bit-identical with the pre-sampler code.
//   stratified   jittered: N planned samples per pixel, each dimension its own
//                random permutation of the N strata (a "padded" scramble,
//                Kensler 2013 permute() by hashing); 2-D draws use nx x ny
//                strata, nx the largest divisor of N <= sqrt(N) (non-square N
//                gives rectangular strata, a prime N 1 x N). Sample index >= N
//                (e.g. --time runs past --spp) or N unknown: independent.
//   sobol        Burley 2020, "Practical Hash-based Owen Scrambling" (JCGT 9(4)):
//                per dimension, the sample index is Owen-scrambled (a nested
//                uniform permutation of its bits, high bits first) with a hash
//                of (seed, pixel, dimension), then mapped to Sobol dims 0-1 (a
//                (0,2)-sequence) for 2-D draws or van der Corput for 1-D draws,
//                and each coordinate Owen-scrambled. Every power-of-two prefix
//                0..2^m-1 of a pixel's samples maps to an aligned block of 2^m
//                Sobol points, a (0,m,2)-net, and stays one after scrambling:
//                the property holds for any pass count of a --time run. Other
//                counts: a prefix of the sequence (well distributed, not a net).
// Unbounded draws (delta and ratio tracking) and dimensions >= kTableSize use
// rng(): for independent the same stream, otherwise Rng(seed, pixel, index).
#pragma once

#include <cstdint>
#include <string>

#include "rng.h"
#include "sampling.h"

namespace tb {

enum class SamplerKind { Independent, Stratified, Sobol };

// "independent", "stratified" or "sobol"; anything else throws std::invalid_argument.
SamplerKind parseSamplerKind(const std::string& name);
const char* samplerName(SamplerKind kind);
inline constexpr const char* kSamplerNames = "independent, stratified, sobol";

// Dimension layout (one dimension = one 1-D or one 2-D draw):
//   0 film position (2-D), 1 lens (2-D, reserved: the camera is a pinhole),
//   camera bounce b (vertex b + 1 of the camera path, b = 0 at the first hit)
//   at 2 + 5 b: light choice (1-D), light point (2-D), lobe (1-D), BSDF or
//   phase direction (2-D), Russian roulette (1-D);
//   the light subpath (bdpt, lt) from kLightSubpath: light choice (1-D), light
//   point (2-D), emission direction (2-D), then bounce b at kLightSubpath + 3 +
//   5 b with the same five slots.
namespace dims {
inline constexpr int kFilm = 0, kLens = 1;
enum Slot : int { kLightChoice = 0, kLightPoint = 1, kLobe = 2, kDirection = 3, kRoulette = 4, kPerBounce = 5 };
inline constexpr int kLightSubpath = 1024;
inline constexpr int kTableSize = 2048;
constexpr int camera(int bounce, Slot s) { return 2 + kPerBounce * bounce + s; }
inline constexpr int kLightEmitChoice = kLightSubpath, kLightEmitPoint = kLightSubpath + 1,
                     kLightEmitDirection = kLightSubpath + 2;
constexpr int light(int bounce, Slot s) { return kLightSubpath + 3 + kPerBounce * bounce + s; }
}  // namespace dims

namespace lowdisc {
constexpr uint32_t reverseBits(uint32_t x) {
    x = __builtin_bswap32(x);  // bytes; then nibbles, pairs, bits
    x = ((x & 0x0f0f0f0fu) << 4) | ((x & 0xf0f0f0f0u) >> 4);
    x = ((x & 0x33333333u) << 2) | ((x & 0xccccccccu) >> 2);
    return ((x & 0x55555555u) << 1) | ((x & 0xaaaaaaaau) >> 1);
}
// Laine-Karras style hash with Burley's constants: bit j of the result is bit j
// of x flipped by a function of bits < j (adds and products by even numbers
// only carry upwards), so it is a bijection and a nested scramble from the low bit.
constexpr uint32_t laineKarras(uint32_t x, uint32_t seed) {
    x += seed;
    x ^= x * 0x6c50b47cu;
    x ^= x * 0xb82f1e52u;
    x ^= x * 0xc7afe638u;
    x ^= x * 0x8d22f6e6u;
    return x;
}
// Nested uniform (Owen) scramble of a 32-digit base-2 fraction: digit k (from
// the most significant) is flipped by a hash of the digits before it.
constexpr uint32_t owenScramble(uint32_t x, uint32_t seed) { return reverseBits(laineKarras(reverseBits(x), seed)); }
// Sobol dimension 0 (van der Corput) and 1 (generator: Pascal's triangle mod
// 2, v_0 = 2^31, v_{k+1} = v_k ^ (v_k >> 1)), as 32-bit fractions.
constexpr uint32_t sobol0(uint32_t i) { return reverseBits(i); }
constexpr uint32_t sobol1(uint32_t i) {
    uint32_t x = 0;
    for (uint32_t v = 1u << 31; i; i >>= 1, v ^= v >> 1)
        if (i & 1) x ^= v;
    return x;
}
// reverseBits(sobol1(i)) by four byte tables (the map is linear over GF(2):
// the XOR of the images of i's bytes), for the sampler's hot path.
uint32_t sobol1Reversed(uint32_t i);
// A pseudo-random permutation of [0, n) indexed by p (Kensler 2013,
// "Correlated Multi-Jittered Sampling"): a hash bijective on the next power of
// two, cycle-walked into [0, n).
uint32_t permute(uint32_t i, uint32_t n, uint32_t p);
// The top 24 bits as a float in [0, 1) (exact).
constexpr float toUnit(uint32_t x) { return float(x >> 8) * 0x1p-24f; }
}  // namespace lowdisc

// Shirley and Chiu 1997 concentric square-to-disk map, returned as (r^2,
// phi / 2 pi): fed to a polar map (r = sqrt(u.x), phi = 2 pi u.y, as in
// sampleCosineHemisphere) it gives the concentric point, which keeps strata
// compact. Measure preserving: uniform in, uniform out.
Vec2 concentricAsPolar(Vec2 u);

class Sampler {
public:
    // plannedCount: samples per pixel the run plans (stratified needs it; <= 0: unknown).
    Sampler(SamplerKind kind, uint64_t seed, uint64_t pixel, uint64_t index, int64_t plannedCount = 0);

    SamplerKind kind() const { return kind_; }
    float get1D(int dim) {
        switch (kind_) {
            case SamplerKind::Independent: return rng_.uniform();
            case SamplerKind::Sobol: return dim < dims::kTableSize ? sobol1D(dim) : rng_.uniform();
            case SamplerKind::Stratified: return stratified1D(dim);
        }
        return rng_.uniform();
    }
    Vec2 get2D(int dim) {
        switch (kind_) {
            case SamplerKind::Independent: break;
            case SamplerKind::Sobol:
                if (dim < dims::kTableSize) return sobol2D(dim);
                break;
            case SamplerKind::Stratified: return stratified2D(dim);
        }
        const float x = rng_.uniform();
        const float y = rng_.uniform();
        return {x, y};
    }
    // A 2-D draw for a polar map (cosine hemisphere, disk): concentricAsPolar
    // of get2D, except for independent (the polar map as before, bit-identical).
    Vec2 get2DPolar(int dim) {
        const Vec2 u = get2D(dim);
        return kind_ == SamplerKind::Independent ? u : concentricAsPolar(u);
    }
    // Unbounded draws (tracking, rejection) and anything outside the layout.
    Rng& rng() { return rng_; }

private:
    // 64 hashed bits per (seed, pixel, dimension): the index shuffle's seed and the x scramble's.
    uint64_t dimHash(int dim) const { return mix64(pixelKey_ ^ (uint64_t(dim) + 1) * 0xd1b54a32d192ed03ull); }
    uint32_t dimSeed(int dim) const { return uint32_t(dimHash(dim)); }
    float sobol1D(int dim) const;
    Vec2 sobol2D(int dim) const;
    float stratified1D(int dim);
    Vec2 stratified2D(int dim);

    SamplerKind kind_;
    uint32_t index_, reversedIndex_;
    uint32_t planned_ = 0;   // stratified: N (0 = unknown)
    uint32_t nx_ = 1, ny_ = 1;  // stratified 2-D: nx x ny = N
    uint64_t pixelKey_;
    Rng rng_;
};

}  // namespace tb
