#include "core/sampling/sampler.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace tb {

SamplerKind parseSamplerKind(const std::string& name) {
    if (name == "independent") return SamplerKind::Independent;
    if (name == "stratified") return SamplerKind::Stratified;
    if (name == "sobol") return SamplerKind::Sobol;
    throw std::invalid_argument("unknown sampler '" + name + "' (valid: " + kSamplerNames + ")");
}

const char* samplerName(SamplerKind kind) {
    switch (kind) {
        case SamplerKind::Independent: return "independent";
        case SamplerKind::Stratified: return "stratified";
        case SamplerKind::Sobol: return "sobol";
    }
    return "?";
}

namespace lowdisc {

uint32_t permute(uint32_t i, uint32_t n, uint32_t p) {
    uint32_t w = n - 1;  // mask of the next power of two
    w |= w >> 1, w |= w >> 2, w |= w >> 4, w |= w >> 8, w |= w >> 16;
    do {  // every step is a bijection of [0, w]; walk until the value is < n
        i ^= p;
        i *= 0xe170893du;
        i ^= p >> 16;
        i ^= (i & w) >> 4;
        i ^= p >> 8;
        i *= 0x0929eb3fu;
        i ^= p >> 23;
        i ^= (i & w) >> 1;
        i *= 1 | p >> 27;
        i *= 0x6935fa69u;
        i ^= (i & w) >> 11;
        i *= 0x74dcb303u;
        i ^= (i & w) >> 2;
        i *= 0x9e501cc3u;
        i ^= (i & w) >> 2;
        i *= 0xc860a3dfu;
        i &= w;
        i ^= i >> 5;
    } while (i >= n);
    return (i + p) % n;
}

// rev(sobol1(i)): bit r of it is the XOR of the bits k of i with C(k, r) odd,
// i.e. (Lucas) with r's bits a subset of k's: a superset sum over GF(2), one
// butterfly per bit of r (Pascal's matrix mod 2 is a Kronecker power of [1 1; 0 1]).
uint32_t sobol1Reversed(uint32_t i) {
    i ^= (i >> 1) & 0x55555555u;
    i ^= (i >> 2) & 0x33333333u;
    i ^= (i >> 4) & 0x0f0f0f0fu;
    i ^= (i >> 8) & 0x00ff00ffu;
    i ^= (i >> 16) & 0x0000ffffu;
    return i;
}

namespace {
// The three seeds of one dimension: one hash of the pixel's first key offset
// by a Weyl sequence in the dimension (distinct for every dim < 2^32), and
// that hash keyed by the pixel's other two keys for the x and y scrambles.
struct DimSeeds {
    uint32_t index, x, y;
};
inline DimSeeds dimSeeds(SobolKeys keys, uint32_t dim) {
    const uint32_t h = hash32(keys.index + (dim + 1) * 0x9e3779b9u);
    return {h, h ^ keys.x, h + keys.y};
}
// Burley 2020 listing: j = owenScramble(index) (the shuffle), x =
// owenScramble(sobol0(j)), y = owenScramble(sobol1(j)); with owenScramble(v) =
// rev(LK(rev(v))) and sobol0 = rev, x = rev(LK(j)), and the reversals of the
// index (once per sampler) and of sobol1 (in its butterfly) are folded away.
inline void sobolLane(uint32_t reversedIndex, SobolKeys keys, uint32_t dim, uint32_t& x, uint32_t& y) {
    const DimSeeds s = dimSeeds(keys, dim);
    const uint32_t j = reverseBits(laineKarras(reversedIndex, s.index));
    x = reverseBits(laineKarras(j, s.x));
    y = reverseBits(laineKarras(sobol1Reversed(j), s.y));
}

// The portable loop; compiled for AVX2 too (the compiler vectorises it, 8 lanes).
__attribute__((target_clones("avx2", "default")))
void sobolBlockScalar(uint32_t reversedIndex, SobolKeys keys, int base, SobolBlock& out) {
    for (int k = 0; k < kSobolBlock; ++k) {
        uint32_t x, y;
        sobolLane(reversedIndex, keys, uint32_t(base + k), x, y);
        out.ux[k] = toUnit(x);
        out.uy[k] = toUnit(y);
    }
}

// 16 lanes with AVX-512 (F, BW) and GFNI, by hand: the compiler does not find
// that one affine byte transform reverses the bits of every byte (the matrix
// is the anti-diagonal) and a shuffle the bytes.
// GCC 12's own AVX-512 headers trip -Wuninitialized (_mm512_undefined_*, a GCC 12 bug).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#define TB_AVX512 __attribute__((target("avx512f,avx512bw,gfni")))
TB_AVX512 inline __m512i mul16(__m512i a, uint32_t c) { return _mm512_mullo_epi32(a, _mm512_set1_epi32(int(c))); }
TB_AVX512 inline __m512i xorShr16(__m512i a, int s) { return _mm512_xor_si512(a, _mm512_srli_epi32(a, s)); }
TB_AVX512 inline __m512i hash16(__m512i x) { return xorShr16(mul16(xorShr16(mul16(xorShr16(x, 16), 0x7feb352du), 15), 0x846ca68bu), 16); }
TB_AVX512 inline __m512i laineKarras16(__m512i x, __m512i seed) {
    x = _mm512_add_epi32(x, seed);
    for (uint32_t c : {0x6c50b47cu, 0xb82f1e52u, 0xc7afe638u, 0x8d22f6e6u}) x = _mm512_xor_si512(x, mul16(x, c));
    return x;
}
TB_AVX512 inline __m512i reverseBits16(__m512i x) {
    const __m512i bswap = _mm512_broadcast_i32x4(_mm_setr_epi32(0x00010203, 0x04050607, 0x08090a0b, 0x0c0d0e0f));
    return _mm512_gf2p8affine_epi64_epi8(_mm512_shuffle_epi8(x, bswap), _mm512_set1_epi64(0x8040201008040201ll), 0);
}
TB_AVX512 inline __m512i sobol1Reversed16(__m512i i) {
    const int shift[5] = {1, 2, 4, 8, 16};
    const uint32_t mask[5] = {0x55555555u, 0x33333333u, 0x0f0f0f0fu, 0x00ff00ffu, 0x0000ffffu};
    for (int s = 0; s < 5; ++s)
        i = _mm512_xor_si512(i, _mm512_and_si512(_mm512_srli_epi32(i, shift[s]), _mm512_set1_epi32(int(mask[s]))));
    return i;
}
TB_AVX512 inline __m512 toUnit16(__m512i x) {
    return _mm512_mul_ps(_mm512_cvtepi32_ps(_mm512_srli_epi32(x, 8)), _mm512_set1_ps(0x1p-24f));
}
TB_AVX512 void sobolBlockAvx512(uint32_t reversedIndex, SobolKeys keys, int base, SobolBlock& out) {
    const __m512i index = _mm512_set1_epi32(int(reversedIndex));
    const __m512i lane = _mm512_setr_epi32(1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16);
#pragma GCC unroll 2
    for (int g = 0; g < kSobolBlock; g += 16) {
        const __m512i d = mul16(_mm512_add_epi32(lane, _mm512_set1_epi32(base + g)), 0x9e3779b9u);
        const __m512i h = hash16(_mm512_add_epi32(_mm512_set1_epi32(int(keys.index)), d));
        const __m512i j = reverseBits16(laineKarras16(index, h));
        const __m512i x = reverseBits16(laineKarras16(j, _mm512_xor_si512(h, _mm512_set1_epi32(int(keys.x)))));
        const __m512i y = reverseBits16(laineKarras16(sobol1Reversed16(j), _mm512_add_epi32(h, _mm512_set1_epi32(int(keys.y)))));
        _mm512_storeu_ps(out.ux + g, toUnit16(x));
        _mm512_storeu_ps(out.uy + g, toUnit16(y));
    }
}
#undef TB_AVX512
#pragma GCC diagnostic pop

// concentricAsPolar of every point, a loop the compiler vectorises (for AVX2 too).
__attribute__((target_clones("avx512f", "avx2", "default")))
void polarBlock(SobolBlock& out) {
    for (int k = 0; k < kSobolBlock; ++k) {
        const Vec2 p = concentricAsPolar({out.ux[k], out.uy[k]});
        out.polarR2[k] = p.x;
        out.polarT[k] = p.y;
    }
}
// Read during static initialisation, so the CPU model is initialised first (GCC's rule).
const bool kHasAvx512 = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("gfni");
}();
}  // namespace

void sobolBlock(uint32_t reversedIndex, SobolKeys keys, int base, SobolBlock& out) {
    if (kHasAvx512) sobolBlockAvx512(reversedIndex, keys, base, out);
    else sobolBlockScalar(reversedIndex, keys, base, out);
    polarBlock(out);
}

void sobolBlockPortable(uint32_t reversedIndex, SobolKeys keys, int base, SobolBlock& out) {
    sobolBlockScalar(reversedIndex, keys, base, out);
    polarBlock(out);
}

void sobolPoint(uint32_t reversedIndex, SobolKeys keys, int dim, uint32_t& x, uint32_t& y) {
    sobolLane(reversedIndex, keys, uint32_t(dim), x, y);
}

}  // namespace lowdisc


Sampler::Sampler(SamplerKind kind, uint64_t seed, uint64_t pixel, uint64_t index, int64_t plannedCount)
    : kind_(kind), index_(uint32_t(index)), reversedIndex_(lowdisc::reverseBits(uint32_t(index))),
      pixelKey_(mix64(mix64(seed ^ 0x5851f42d4c957f2dull) ^ mix64(pixel + 0x14057b7ef767814full))),
      rng_(seed, pixel, index) {
    if (kind_ == SamplerKind::Sobol) {
        const uint64_t k2 = mix64(pixelKey_ ^ 0x2545f4914f6cdd1dull);
        sobolKeys_ = {uint32_t(pixelKey_), uint32_t(pixelKey_ >> 32), uint32_t(k2)};
    }
    if (kind_ == SamplerKind::Stratified && plannedCount > 0 && plannedCount <= (int64_t(1) << 30)) {
        planned_ = uint32_t(plannedCount);
        for (uint32_t d = 1; uint64_t(d) * d <= planned_; ++d)
            if (planned_ % d == 0) nx_ = d;
        ny_ = planned_ / nx_;
    }
}

namespace {
constexpr float kBelowOne = 0x1.fffffep-1f;
float unit24(uint64_t bits) { return float(bits & 0xffffffu) * 0x1p-24f; }
}  // namespace

// Stratum permute(index) of N in this dimension, jittered by a hash of (pixel, index, dim).
float Sampler::stratified1D(int dim) {
    if (planned_ == 0 || index_ >= planned_ || dim >= dims::kTableSize) return rng_.uniform();
    const uint32_t s = dimSeed(dim);
    const uint32_t k = lowdisc::permute(index_, planned_, s);
    const uint64_t h = mix64(pixelKey_ ^ mix64((uint64_t(index_) << 32) ^ uint64_t(dim)));
    return std::min(float((double(k) + double(unit24(h))) / double(planned_)), kBelowOne);
}

Vec2 Sampler::stratified2D(int dim) {
    if (planned_ == 0 || index_ >= planned_ || dim >= dims::kTableSize) {
        const float x = rng_.uniform();
        const float y = rng_.uniform();
        return {x, y};
    }
    const uint32_t s = dimSeed(dim);
    const uint32_t k = lowdisc::permute(index_, planned_, s);
    const uint64_t h = mix64(pixelKey_ ^ mix64((uint64_t(index_) << 32) ^ uint64_t(dim)));
    const double jx = unit24(h), jy = unit24(h >> 24);
    return {std::min(float((double(k % nx_) + jx) / double(nx_)), kBelowOne),
            std::min(float((double(k / nx_) + jy) / double(ny_)), kBelowOne)};
}

}  // namespace tb
