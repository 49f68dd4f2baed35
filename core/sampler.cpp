#include "sampler.h"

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

namespace {
struct Sobol1Tables {
    uint32_t t[4][256];
};
constexpr Sobol1Tables makeSobol1Tables() {
    Sobol1Tables s{};
    for (int b = 0; b < 4; ++b)
        for (uint32_t v = 0; v < 256; ++v) s.t[b][v] = reverseBits(sobol1(v << (8 * b)));
    return s;
}
constexpr Sobol1Tables kSobol1 = makeSobol1Tables();
// A 32-bit integer hash (Wellons' lowbias32) for the y scramble's seed.
constexpr uint32_t hash32(uint32_t x) {
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    return x ^ (x >> 16);
}
}  // namespace

uint32_t sobol1Reversed(uint32_t i) {
    return kSobol1.t[0][i & 0xff] ^ kSobol1.t[1][(i >> 8) & 0xff] ^ kSobol1.t[2][(i >> 16) & 0xff] ^ kSobol1.t[3][i >> 24];
}

}  // namespace lowdisc

Vec2 concentricAsPolar(Vec2 u) {
    const float a = 2 * u.x - 1, b = 2 * u.y - 1;
    if (a == 0 && b == 0) return {0, 0};
    // Shirley-Chiu: |a| > |b|: r = a, phi = pi/4 b/a; else r = b, phi = pi/2 - pi/4 a/b.
    // In turns (phi / 2 pi); a negative r is the opposite point, half a turn on.
    float r, t;
    if (std::fabs(a) > std::fabs(b)) {
        r = a, t = b / (8 * a);
    } else {
        r = b, t = 0.25f - a / (8 * b);
    }
    if (r < 0) r = -r, t += 0.5f;
    t -= std::floor(t);
    constexpr float kBelowOne = 0x1.fffffep-1f;
    return {std::min(r * r, kBelowOne), std::min(t, kBelowOne)};
}

Sampler::Sampler(SamplerKind kind, uint64_t seed, uint64_t pixel, uint64_t index, int64_t plannedCount)
    : kind_(kind), index_(uint32_t(index)), reversedIndex_(lowdisc::reverseBits(uint32_t(index))),
      pixelKey_(mix64(mix64(seed ^ 0x5851f42d4c957f2dull) ^ mix64(pixel + 0x14057b7ef767814full))),
      rng_(seed, pixel, index) {
    if (kind_ == SamplerKind::Stratified && plannedCount > 0 && plannedCount <= (int64_t(1) << 30)) {
        planned_ = uint32_t(plannedCount);
        for (uint32_t d = 1; uint64_t(d) * d <= planned_; ++d)
            if (planned_ % d == 0) nx_ = d;
        ny_ = planned_ / nx_;
    }
}

// Burley 2020 listing: j = owenScramble(index) (the shuffle), x =
// owenScramble(sobol0(j)), y = owenScramble(sobol1(j)); with owenScramble(v) =
// rev(LK(rev(v))) and sobol0 = rev, x = rev(LK(j)), and the reversals of the
// index (once per sampler) and of sobol1 (in its tables) are folded away.
float Sampler::sobol1D(int dim) const {
    const uint64_t h = dimHash(dim);
    const uint32_t j = lowdisc::reverseBits(lowdisc::laineKarras(reversedIndex_, uint32_t(h)));
    return lowdisc::toUnit(lowdisc::reverseBits(lowdisc::laineKarras(j, uint32_t(h >> 32))));
}

Vec2 Sampler::sobol2D(int dim) const {
    const uint64_t h = dimHash(dim);
    const uint32_t j = lowdisc::reverseBits(lowdisc::laineKarras(reversedIndex_, uint32_t(h)));
    const uint32_t sy = lowdisc::hash32(uint32_t(h >> 32) ^ 0x9e3779b9u);
    return {lowdisc::toUnit(lowdisc::reverseBits(lowdisc::laineKarras(j, uint32_t(h >> 32)))),
            lowdisc::toUnit(lowdisc::reverseBits(lowdisc::laineKarras(lowdisc::sobol1Reversed(j), sy)))};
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
