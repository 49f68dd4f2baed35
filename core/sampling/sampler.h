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

#include "core/sampling/rng.h"
#include "core/sampling/sampling.h"

namespace tb {

enum class SamplerKind { Independent, Stratified, Sobol };

// The default everywhere (CLI, experiment configs, RenderSettings): the
// sampler measured best (README "Samplers"). Tests that derive their
// tolerances from i.i.d. passes ask for independent explicitly.
inline constexpr SamplerKind kDefaultSampler = SamplerKind::Sobol;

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

// Shirley and Chiu 1997 concentric square-to-disk map, returned as (r^2,
// phi / 2 pi): fed to a polar map (r = sqrt(u.x), phi = 2 pi u.y, as in
// sampleCosineHemisphere) it gives the concentric point, which keeps strata
// compact. Measure preserving: uniform in, uniform out.
inline Vec2 concentricAsPolar(Vec2 u) {
    const float a = 2 * u.x - 1, b = 2 * u.y - 1;
    // Shirley-Chiu: |a| > |b|: r = a, phi = pi/4 b/a; else r = b, phi = pi/2 - pi/4 a/b.
    // In turns (phi / 2 pi); a negative r is the opposite point, half a turn on.
    // Written with selects, not branches: the octant of a low-discrepancy point
    // is unpredictable, and mispredictions cost more than the map itself.
    const bool major = std::fabs(a) > std::fabs(b);
    const float r = major ? a : b;
    const float num = major ? b : -a;
    const float den = r == 0 ? 1.0f : r;  // a = b = 0: the centre, returned as (0, 0)
    float t = (major ? 0.0f : 0.25f) + num / (8 * den);
    const float rAbs = std::fabs(r);
    t += r < 0 ? 0.5f : 0.0f;
    t += t < 0 ? 1.0f : 0.0f;  // t - floor(t): t >= -1/8 here
    constexpr float kBelowOne = 0x1.fffffep-1f;
    return {std::min(rAbs * rAbs, kBelowOne), r == 0 ? 0.0f : std::min(t, kBelowOne)};
}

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
// Wellons' lowbias32 integer hash (a bijection of 32-bit words).
constexpr uint32_t hash32(uint32_t x) {
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    return x ^ (x >> 16);
}
// Sobol dimension 0 (van der Corput) and 1 (generator: Pascal's triangle mod
// 2, v_0 = 2^31, v_{k+1} = v_k ^ (v_k >> 1)), as 32-bit fractions.
constexpr uint32_t sobol0(uint32_t i) { return reverseBits(i); }
constexpr uint32_t sobol1(uint32_t i) {
    uint32_t x = 0;
    for (uint32_t v = 1u << 31; i; i >>= 1, v ^= v >> 1)
        if (i & 1) x ^= v;
    return x;
}
// reverseBits(sobol1(i)) in five shift-mask-XOR steps, for the sampler's hot path.
uint32_t sobol1Reversed(uint32_t i);
// One block of kSobolBlock consecutive dimensions (base, base + 1, ...) of
// one pixel sample, as 32-bit fractions x[k], y[k]: the index shuffled per
// dimension, j = rev(LK(rev(index), sIdx)), then x = rev(LK(j, sX)) and
// y = rev(LK(rev(sobol1(j)), sY)), the three seeds hashed from the pixel's
// keys and the dimension. The lanes are independent: 16 at a time with
// AVX-512 and GFNI, else a loop the compiler vectorises (8 lanes with AVX2),
// picked at run time; all give the same bits. A whole block is evaluated at
// the first draw in it.
inline constexpr int kSobolBlock = 32;
struct SobolKeys {
    uint32_t index, x, y;  // per (seed, pixel): hashed once per Sampler
};
// A block as the Sampler serves it: the points as floats (toUnit; x alone
// serves a 1-D draw) and their concentricAsPolar images for get2DPolar.
struct SobolBlock {
    float ux[kSobolBlock], uy[kSobolBlock], polarR2[kSobolBlock], polarT[kSobolBlock];
};
void sobolBlock(uint32_t reversedIndex, SobolKeys keys, int base, SobolBlock& out);
// The same block from the portable loop, never the AVX-512 kernel (tests
// compare the two bit for bit).
void sobolBlockPortable(uint32_t reversedIndex, SobolKeys keys, int base, SobolBlock& out);
// The same numbers one dimension at a time (tests compare it with the block).
void sobolPoint(uint32_t reversedIndex, SobolKeys keys, int dim, uint32_t& x, uint32_t& y);
// A pseudo-random permutation of [0, n) indexed by p (Kensler 2013,
// "Correlated Multi-Jittered Sampling"): a hash bijective on the next power of
// two, cycle-walked into [0, n).
uint32_t permute(uint32_t i, uint32_t n, uint32_t p);
// The top 24 bits as a float in [0, 1) (exact).
constexpr float toUnit(uint32_t x) { return float(x >> 8) * 0x1p-24f; }
}  // namespace lowdisc

// Numbers served from outside the layout's generators: a Markov chain's
// state in primary sample space (integrators/mcmc/primary_samples.h). A
// Sampler built on a source asks it for every 1-D and 2-D draw; rng() stays
// the Sampler's own, for unbounded draws.
class SampleSource {
public:
    virtual Vec2 get2D(int dim) = 0;
    virtual float get1D(int dim) = 0;

protected:
    ~SampleSource() = default;
};

class Sampler {
public:
    // plannedCount: samples per pixel the run plans (stratified needs it; <= 0: unknown).
    Sampler(SamplerKind kind, uint64_t seed, uint64_t pixel, uint64_t index, int64_t plannedCount = 0);
    // Draws from `source`; rng() is `rng` (polar draws are served as they come, as for independent).
    Sampler(SampleSource& source, Rng rng) : kind_(SamplerKind::Independent), index_(0), reversedIndex_(0), pixelKey_(0), rng_(rng), source_(&source) {}

    SamplerKind kind() const { return kind_; }
    float get1D(int dim) {
        if (source_) [[unlikely]] return source_->get1D(dim);
        switch (kind_) {
            case SamplerKind::Independent: return rng_.uniform();
            case SamplerKind::Sobol: return dim < dims::kTableSize ? sobol1D(dim) : rng_.uniform();
            case SamplerKind::Stratified: return stratified1D(dim);
        }
        return rng_.uniform();
    }
    Vec2 get2D(int dim) {
        if (source_) [[unlikely]] return source_->get2D(dim);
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
        if (kind_ == SamplerKind::Sobol && dim < dims::kTableSize) {
            const lowdisc::SobolBlock* b;
            const int k = sobolLane(dim, b);  // mapped with the block, vectorised
            return {b->polarR2[k], b->polarT[k]};
        }
        const Vec2 u = get2D(dim);
        return kind_ == SamplerKind::Independent ? u : concentricAsPolar(u);
    }
    // Unbounded draws (tracking, rejection) and anything outside the layout.
    Rng& rng() { return rng_; }

private:
    // stratified: 64 hashed bits per (seed, pixel, dimension), the permutation's seed.
    uint64_t dimHash(int dim) const { return mix64(pixelKey_ ^ (uint64_t(dim) + 1) * 0xd1b54a32d192ed03ull); }
    uint32_t dimSeed(int dim) const { return uint32_t(dimHash(dim)); }
    float sobol1D(int dim) {
        const lowdisc::SobolBlock* b;
        const int k = sobolLane(dim, b);
        return b->ux[k];
    }
    Vec2 sobol2D(int dim) {
        const lowdisc::SobolBlock* b;
        const int k = sobolLane(dim, b);
        return {b->ux[k], b->uy[k]};
    }
    // The lane of dim in its cached block, filling the block first if needed.
    // Two caches, camera dimensions and light-subpath ones, because bdpt
    // interleaves them (connections draw camera dimensions after the light subpath).
    int sobolLane(int dim, const lowdisc::SobolBlock*& block) {
        const int base = dim & ~(lowdisc::kSobolBlock - 1);
        const int c = dim >= dims::kLightSubpath;
        if (base != sobolBase_[c]) {
            lowdisc::sobolBlock(reversedIndex_, sobolKeys_, base, sobol_[c]);
            sobolBase_[c] = base;
        }
        block = &sobol_[c];
        return dim - base;
    }
    float stratified1D(int dim);
    Vec2 stratified2D(int dim);

    SamplerKind kind_;
    uint32_t index_, reversedIndex_;
    uint32_t planned_ = 0;   // stratified: N (0 = unknown)
    uint32_t nx_ = 1, ny_ = 1;  // stratified 2-D: nx x ny = N
    uint64_t pixelKey_;
    Rng rng_;
    // sobol: per cache, the block of dimensions last evaluated (base -1: none yet).
    lowdisc::SobolKeys sobolKeys_{};
    int sobolBase_[2] = {-1, -1};
    lowdisc::SobolBlock sobol_[2];
    SampleSource* source_ = nullptr;
};

}  // namespace tb
