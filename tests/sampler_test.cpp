// Samplers (core/sampling/sampler.h): the independent sampler reproduces the images of
// the code before samplers bit for bit; stratification of the 2-D projections
// before and after scrambling; scrambles that differ between pixels and seeds;
// determinism for any thread count; convergence on a pixel integral with a
// known answer (sobol's error falls faster than independent's).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <numeric>
#include <map>
#include <set>

#include "core/scene/camera.h"
#include "core/sampling/sampler.h"
#include "tests/test_util.h"

namespace {

using tb::Sampler;
using tb::SamplerKind;
namespace lowdisc = tb::lowdisc;

uint64_t filmHash(const tb::Film& film) {  // FNV-1a over the accumulated doubles
    uint64_t h = 0xcbf29ce484222325ull;
    for (int l = 0; l < film.layers(); ++l)
        for (double v : film.sums(l)) {
            unsigned char b[8];
            std::memcpy(b, &v, 8);
            for (unsigned char c : b) h = (h ^ c) * 0x100000001b3ull;
        }
    return h;
}

tb::RenderOutput renderSmall(const tb::Scene& scene, const std::string& integrator, const std::vector<std::string>& params,
                             SamplerKind kind, int threads, int w = 20, int h = 15, int spp = 3, uint64_t seed = 11) {
    const tb::Camera camera(tb::CameraParams{}, w, h);
    tb::RenderContext ctx{scene, camera, 5, {}, seed};
    auto integ = tb::makeIntegrator(integrator, tb::ParamMap::fromStrings(params));
    tb::RenderSettings s;
    s.spp = spp;
    s.threads = threads;
    s.sampler = kind;
    return tb::render(ctx, *integ, s);
}

// Hashes of 20 x 15 images, 3 spp, seed 11, max bounces 5, 2 threads, rendered
// by the code before samplers (commit fc183cf, Rng& in Integrator::sample): the
// conversion of every integrator to Sampler must draw the same numbers in the
// same order. (Same compiler and flags: a different toolchain may round differently.)
// Embree picks its kernels by the CPU, and they round differently (its SSE and
// AVX kernels give other bits again), so each image has a hash per kernel set:
// avx512 as recorded on an AVX-512 machine; avx2 rendered by commit 60d25e4
// (which matched every avx512 hash there) on an AVX2 machine without AVX-512.
// ppm's rows were re-recorded when its fixed-radius estimate began to sum
// the photons in index order (the same bits for every range search), and
// again when the photon maps began to store their photons in the grid's
// spatial order (fewer cache misses; pm's and vpm's images kept their bits):
// 0, not yet recorded, in the avx512 column (the test prints the hash it
// renders there). The sse42 column holds everywhere: every image rendered
// again with Embree held to its SSE4.2 kernels (ptmis, ppm and vpm's beam by this code; the
// other 18 equal what 60d25e4 renders so), so a CPU whose own
// kernels have no column, or a row without its avx512 hash, is still checked.
enum class EmbreeIsa { Avx512, Avx2, Other };
// Embree 3's choice: AVX-512 for F+CD+DQ+BW+VL, AVX2 for AVX2+FMA+BMI1+BMI2.
EmbreeIsa embreeIsa() {
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512cd") && __builtin_cpu_supports("avx512dq") &&
        __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl"))
        return EmbreeIsa::Avx512;
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && __builtin_cpu_supports("bmi") &&
        __builtin_cpu_supports("bmi2"))
        return EmbreeIsa::Avx2;
    return EmbreeIsa::Other;
}
struct Golden {
    const char* scene;
    const char* integrator;
    std::vector<std::string> params;
    uint64_t avx512, avx2;  // the hash where Embree runs its AVX-512 or its AVX2 kernels
    uint64_t sse42;         // with Embree held to its SSE4.2 kernels (TESTBED_EMBREE_CONFIG), on any CPU
};
const std::vector<Golden> kGolden = {
    {"scene3.geom", "pt", {}, 0x743e72c2e05afb90ull, 0xab3712a6c3b7bbd2ull, 0x39c6891b0aa4ad52ull},
    {"scene3.geom", "pt", {"rr=true", "rr_depth=1"}, 0x7f5965f90b133755ull, 0xa25de2fc323ac655ull, 0x60209a4a5754f02bull},
    {"scene3.geom", "bdpt", {"vmis=false"}, 0x4c2b65d02c0026ccull, 0x5241fbee4d7d4599ull, 0xb080b1d021e169a4ull},
    {"scene3.geom", "lt", {}, 0x7f83ddf273747480ull, 0x6695ad24b452d8e5ull, 0x3a5d7a2e72cd271eull},
    {"scene3.geom", "pm", {"photons=2000", "caustic_photons=2000"}, 0xb2c6a66a48e693b9ull, 0x079f41e85f710b76ull, 0x72983b2b3c68089dull},
    {"scene3.geom", "ppm", {"photons_per_pass=2000", "estimate=photons"}, 0x3f9e1f67c32f538bull, 0x6729becb1ce34ae2ull, 0xc5d30c288dfb1654ull},
    {"scene5.geom", "pt", {}, 0x68a47aa07970ab4bull, 0xdca43628224dda5bull, 0x6ad6c8360281c984ull},
    {"scene5.geom", "bdpt", {"vmis=false"}, 0xad7598ac28c6681eull, 0xbb84f30b2a19facdull, 0xe24d5446d834c6e2ull},
    {"scene5.geom", "lt", {}, 0x0a0ebb2a52a45449ull, 0x42708f40f684b5e8ull, 0x36f2fbc2c0fea5d0ull},
    {"scene5.geom", "pm", {"photons=2000", "caustic_photons=2000"}, 0x7c572073044f77f6ull, 0xb1341d07cf031b3bull, 0xe8dfd80aa21c69c0ull},
    {"scene5.geom", "ppm", {"photons_per_pass=2000", "estimate=photons"}, 0x652b3654d5d3326eull, 0xe8a6ca51be3d0d38ull, 0xe93a64f3978dcb96ull},
    {"cloud_small.geom", "pt", {"rr=true"}, 0x7821acf4a5abc9c9ull, 0x8d9121ade57fccd3ull, 0x4de80d2a0f829571ull},
    {"cloud_small.geom", "pt", {"majorant=global"}, 0x0c7da161a4a7cab1ull, 0x9807f1b6632ac052ull, 0xda77fc487f7fdb98ull},
    {"scene5.geom", "bdpt", {"emission=veach", "vmis=false"}, 0xfb800f0aa09a38efull, 0xe840d433606c59f9ull, 0x9926ac18cb2a832cull},
    {"scene5.geom", "lt", {"emission=camera"}, 0x6c2bba26ba349e4cull, 0x28a88739361499a5ull, 0x811f0c0a880cb250ull},
    {"scene8.geom", "lt", {"light_paths=power"}, 0x18f651b9cc06deeaull, 0xd5963c090e06f3a7ull, 0xfca4b0c0d805ee87ull},
    // Re-hashed after the light tree's two-level kernel (same probabilities, other
    // rounding); equal to the pre-sampler build of that code (CLI --reference: rmse 0).
    // (light_sampler=tree was bdpt's default then; spatial is now.)
    {"scene8.geom", "bdpt", {"light_sampler=tree", "light_paths=power", "vmis=false"}, 0xfd9f5dece2e35d99ull, 0x4c5ee66c5342736cull, 0xa97dd7f09e5d745eull},
    // bdpt's default since vmis (pre-sampler build of it: rmse 0 at 64 x 48, 6 spp).
    {"scene3.geom", "bdpt", {}, 0x14d084f88da38b7aull, 0x30d085805e2cd3e9ull, 0xcd93d3c5afc91880ull},
    {"scene8.geom", "pt", {"light_sampler=power"}, 0x40be6c9f01b4cae4ull, 0xa4db5ecd265b2f27ull, 0x5b4894199c5f29fdull},
    {"cloud_small.geom", "vpm", {"photons=2000", "volume_photons=2000"}, 0x6a82f8169bf83401ull, 0x21e378f32b7ce5a2ull, 0xdbe8053ec40cb513ull},
    // The guide's example (integrators/README.md), recorded when it was added.
    {"scene5.geom", "ptmis", {}, 0xb551935069f10f6dull, 0x3be3514dff216df0ull, 0x124e322044ad5015ull},
    // ppm's final gathering (its default) and vpm's beam estimate, recorded when they were added.
    {"scene5.geom", "ppm", {"photons_per_pass=2000"}, 0x32f6d58d5d4fdebcull, 0x39542a351079cbd3ull, 0x81f3bcc24ba6ae8eull},
    {"cloud_small.geom", "vpm", {"photons=2000", "volume_photons=2000", "radius=shrinking", "estimator=beam"}, 0xd15067d4d0ba0fbfull, 0x39334903e064843eull, 0xddf7d4f05dd04ab2ull},
    // vcm (connections, merges at the first hit, vmis) and bpm, recorded when they were added.
    // (AVX2 column by TESTBED_EMBREE_CONFIG=isa=avx2 on an AVX-512 machine, which reproduces the AVX2 column of every other row.)
    // (merge_choice=always since vcm's default merges nowhere in its first 8 passes: at 2 spp these are its old default's images.)
    {"scene5.geom", "vcm", {"merge_choice=always"}, 0x900756ad937c450cull, 0x329aa694f3a5a124ull, 0xa633fa0c3fc379d0ull},
    // (bpm with nee=false: its default then, merges and s = 0 alone.)
    {"scene5.geom", "bpm", {"nee=false"}, 0xd6d84b0fbb8d96d8ull, 0x3d42a2e94c1597eaull, 0x2fa87d85e37ddf75ull},
    // vcm and bpm with their luminaires by power on four lights: rendered by the code before their
    // light_sampler and light_paths (commit 8f45abd, whose defaults these were), and their new
    // defaults (spatial light sampler for s = 1, image-driven light paths), recorded when they were added.
    {"scene8.geom", "vcm", {"light_sampler=power", "light_paths=power", "merge_choice=always"}, 0x9b3fb11732dd36c5ull, 0, 0x18efb8f754c3c0b0ull},
    {"scene8.geom", "bpm", {"light_paths=power", "nee=false"}, 0x4e294839967588d8ull, 0, 0x4573a17b8717f5d4ull},
    {"scene8.geom", "vcm", {"merge_choice=always"}, 0xae3b544d42ee4678ull, 0, 0xa8cb2bbb3db70604ull},
    {"scene8.geom", "bpm", {"nee=false"}, 0x230a468b6b21e65bull, 0, 0x32248fbb86c4c2f6ull},
    // bpm's default with next-event estimation (s = 1 by the spatial light sampler), recorded when it was added.
    {"scene5.geom", "bpm", {}, 0x1d1c79f2c0fb334aull, 0, 0xd914dc12343ba36cull},
    {"scene8.geom", "bpm", {}, 0x5ff121da0ce4a9cbull, 0, 0xbdbf83fc1ffcdca9ull},
    // The Markov chains (the sampler reaches only their camera rays of directly seen emission), recorded when they were added.
    {"scene5.geom", "pssmlt", {}, 0x0e7e2cab7e98b8eaull, 0, 0x34150a013b28c701ull},
    {"scene5.geom", "mmlt", {}, 0xb8989af16dc80349ull, 0, 0x57e5f2b37ac0bac7ull},
    // bdpt, lt, vcm and bpm with medium vertices (vcm and bpm with volume merges), recorded when they were added.
    {"cloud_small.geom", "bdpt", {}, 0xcc682de1c1c2a742ull, 0, 0x586d6c73c61bb31cull},
    {"cloud_small.geom", "lt", {}, 0x1b4f9224dc2897a3ull, 0, 0x0c50e03b3bd011a2ull},
    {"cloud_small.geom", "vcm", {"merge=all", "merge_choice=always"}, 0xe18a6eb441bf5672ull, 0, 0xbcdd85351aced671ull},
    {"cloud_small.geom", "bpm", {"merge=all", "nee=false"}, 0xb32184f9bfbaef1full, 0, 0xa5dc4d5a15272637ull},
};

// Sets an environment variable for its lifetime (restores the old value).
class ScopedEnv {
public:
    ScopedEnv(const char* name, const char* value) : name_(name) {
        if (const char* v = std::getenv(name)) old_ = v, had_ = true;
        setenv(name, value, 1);
    }
    ~ScopedEnv() {
        if (had_) setenv(name_, old_.c_str(), 1);
        else unsetenv(name_);
    }

private:
    const char* name_;
    std::string old_;
    bool had_ = false;
};

// Every golden image against `column` (0 there: not recorded, the hash printed).
void expectGoldens(uint64_t Golden::*column, const char* kernels) {
    for (const Golden& g : kGolden) {
        const auto scene = tbtest::loadScene(g.scene);
        const auto out = renderSmall(*scene, g.integrator, g.params, SamplerKind::Independent, 2);
        std::string what = std::string(g.scene) + " " + g.integrator;
        for (const auto& p : g.params) what += " " + p;
        if (g.*column == 0) {
            std::printf("%s: no golden hash for Embree's %s kernels; this one is 0x%016llxull\n", what.c_str(), kernels,
                        static_cast<unsigned long long>(filmHash(out.film)));
            continue;
        }
        EXPECT_EQ(filmHash(out.film), g.*column) << what << " (Embree's " << kernels << " kernels)";
    }
}

TEST(IndependentSampler, ReproducesThePreSamplerImagesBitForBit) {
    {
        const ScopedEnv sse("TESTBED_EMBREE_CONFIG", "isa=sse4.2");
        expectGoldens(&Golden::sse42, "SSE4.2");
    }
    // And with the kernels Embree picks for this CPU, where a column has them.
    switch (embreeIsa()) {
        case EmbreeIsa::Avx512: expectGoldens(&Golden::avx512, "AVX-512"); break;
        case EmbreeIsa::Avx2: expectGoldens(&Golden::avx2, "AVX2"); break;
        case EmbreeIsa::Other: std::printf("no column for Embree's own kernels on this CPU: the SSE4.2 column only\n"); break;
    }
    std::set<std::string> covered;
    for (const Golden& g : kGolden) covered.insert(g.integrator);
    // Integrators compiled in from outside the tree keep their own goldens.
    for (const std::string& name : tb::integratorNames()) {
        if (tb::integratorInfo(name).outOfTree) continue;
        EXPECT_TRUE(covered.count(name)) << name << " has no golden image";
    }
}


// Every elementary interval [a 2^-k, (a+1) 2^-k) x [b 2^-(m-k), (b+1) 2^-(m-k))
// of the unit square holds exactly one of the 2^m points, for every k: a (0,m,2)-net.
::testing::AssertionResult isNet(const std::vector<tb::Vec2>& pts, int m) {
    const uint32_t n = 1u << m;
    if (pts.size() != n) return ::testing::AssertionFailure() << pts.size() << " points, expected " << n;
    for (int k = 0; k <= m; ++k) {
        std::vector<int> count(n, 0);
        for (const tb::Vec2& p : pts) {
            const uint32_t a = uint32_t(double(p.x) * double(1u << k)), b = uint32_t(double(p.y) * double(1u << (m - k)));
            ++count[(a << (m - k)) | b];
        }
        for (uint32_t c = 0; c < n; ++c)
            if (count[c] != 1)
                return ::testing::AssertionFailure() << "interval " << c << " of shape 2^-" << k << " x 2^-" << (m - k)
                                                     << " holds " << count[c] << " points (m = " << m << ")";
    }
    return ::testing::AssertionSuccess();
}

// Each of the n intervals [i / n, (i + 1) / n) holds exactly one value.
::testing::AssertionResult isStratified1D(const std::vector<float>& xs) {
    const size_t n = xs.size();
    std::vector<int> count(n, 0);
    for (float x : xs) ++count[std::min(n - 1, size_t(double(x) * double(n)))];
    for (size_t i = 0; i < n; ++i)
        if (count[i] != 1) return ::testing::AssertionFailure() << "interval " << i << " of " << n << " holds " << count[i];
    return ::testing::AssertionSuccess();
}

TEST(Sobol, UnscrambledPairsAreNetsInEveryAlignedBlock) {
    for (int m = 0; m <= 12; ++m)
        for (uint32_t block : {0u, 1u, 5u, 977u}) {
            std::vector<tb::Vec2> pts;
            for (uint32_t i = 0; i < (1u << m); ++i) {
                const uint32_t j = (block << m) + i;
                pts.push_back({float(double(lowdisc::sobol0(j)) * 0x1p-32), float(double(lowdisc::sobol1(j)) * 0x1p-32)});
            }
            EXPECT_TRUE(isNet(pts, m)) << "block " << block;
        }
}

TEST(Sobol, ButterflyMatchesTheDirectionNumbers) {
    tb::Rng rng(19, 0, 0);  // 10^4 random indices and the first 4096
    for (uint32_t k = 0; k < 14096; ++k) {
        const uint32_t i = k < 4096 ? k : uint32_t(rng.next64());
        EXPECT_EQ(lowdisc::sobol1Reversed(i), lowdisc::reverseBits(lowdisc::sobol1(i))) << i;
    }
}

TEST(Sobol, OwenScrambleIsABijectionThatKeepsPrefixesTogether) {
    // Bit k of the scrambled index depends on bits >= k only, so the indices
    // 0..2^m - 1 map onto one aligned block of 2^m (what keeps prefixes nets).
    for (uint32_t seed : {0u, 1u, 0xdeadbeefu}) {
        for (int m : {1, 4, 10}) {
            std::set<uint32_t> seen;
            uint32_t high = lowdisc::owenScramble(0, seed) >> m;
            for (uint32_t i = 0; i < (1u << m); ++i) {
                const uint32_t j = lowdisc::owenScramble(i, seed);
                EXPECT_EQ(j >> m, high) << "index " << i << " left its block (m = " << m << ", seed " << seed << ")";
                seen.insert(j);
            }
            EXPECT_EQ(seen.size(), size_t(1) << m);
        }
    }
}

// The sampler's draws at several dimensions (the film, a bounce's light point
// and BSDF direction, the light subpath, one past the table: Rng), in two
// pixels and two seeds.
TEST(Sobol, ScrambledPrefixesOfEveryPixelAreNets) {
    for (uint64_t seed : {1ull, 12345ull})
        for (uint64_t pixel : {0ull, 777ull})
            for (int dim : {tb::dims::kFilm, tb::dims::camera(0, tb::dims::kLightPoint), tb::dims::camera(3, tb::dims::kDirection),
                            tb::dims::kLightEmitDirection, tb::dims::light(2, tb::dims::kDirection)})
                for (int m : {0, 1, 4, 7, 10}) {
                    std::vector<tb::Vec2> pts;
                    std::vector<float> xs;
                    for (uint32_t i = 0; i < (1u << m); ++i) {
                        Sampler s(SamplerKind::Sobol, seed, pixel, i);
                        pts.push_back(s.get2D(dim));
                        xs.push_back(s.get1D(dim + 1));
                    }
                    EXPECT_TRUE(isNet(pts, m)) << "seed " << seed << " pixel " << pixel << " dim " << dim;
                    EXPECT_TRUE(isStratified1D(xs)) << "1-D, seed " << seed << " pixel " << pixel << " dim " << dim + 1;
                }
}

// The block the Sampler serves (AVX-512 or AVX2 where the CPU has them) equals
// the portable loop and the one-dimension formula bit for bit, at random keys,
// every block of the table and indices past 2^16.
TEST(Sobol, VectorBlockMatchesThePortableOneBitForBit) {
    tb::Rng rng(23, 0, 0);
    for (int trial = 0; trial < 200; ++trial) {
        const lowdisc::SobolKeys keys{uint32_t(rng.next64()), uint32_t(rng.next64()), uint32_t(rng.next64())};
        const uint32_t rev = lowdisc::reverseBits(trial < 100 ? uint32_t(trial) : uint32_t(rng.next64()));
        const int base = lowdisc::kSobolBlock * (trial % (tb::dims::kTableSize / lowdisc::kSobolBlock));
        lowdisc::SobolBlock a, b;
        lowdisc::sobolBlock(rev, keys, base, a);
        lowdisc::sobolBlockPortable(rev, keys, base, b);
        for (int k = 0; k < lowdisc::kSobolBlock; ++k) {
            uint32_t x, y;
            lowdisc::sobolPoint(rev, keys, base + k, x, y);
            ASSERT_EQ(a.ux[k], lowdisc::toUnit(x)) << base + k;
            ASSERT_EQ(a.uy[k], lowdisc::toUnit(y)) << base + k;
            ASSERT_EQ(a.ux[k], b.ux[k]);
            ASSERT_EQ(a.uy[k], b.uy[k]);
            const tb::Vec2 p = tb::concentricAsPolar({a.ux[k], a.uy[k]});
            ASSERT_EQ(a.polarR2[k], p.x);
            ASSERT_EQ(a.polarT[k], p.y);
            ASSERT_EQ(b.polarR2[k], p.x);
            ASSERT_EQ(b.polarT[k], p.y);
        }
    }
}

// Padding: two dimensions of one pixel are shuffled independently, so their
// pairs across the samples look uniform and uncorrelated. 64 pixels x 256
// samples, dims 2 and 7 (bounce 0's light choice, bounce 1's) and 0 and 1025:
// chi-square over 8 x 8 bins of the 16384 pairs (63 degrees of freedom,
// threshold 103.4 = 1e-3 quantile), and the mean per-pixel correlation of the
// pair, whose sd under independence is 1 / sqrt(255 * 64) = 0.0078 (4 sigma: 0.031).
TEST(Sobol, DimensionsArePaddedIndependently) {
    for (auto [d0, d1] : {std::pair{2, 7}, std::pair{0, tb::dims::kLightSubpath + 1}}) {
        std::vector<int> bins(64, 0);
        double meanCorr = 0;
        for (uint64_t pixel = 0; pixel < 64; ++pixel) {
            double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
            for (uint64_t i = 0; i < 256; ++i) {
                Sampler s(SamplerKind::Sobol, 29, pixel * 977, i);
                const double x = s.get1D(d0), y = s.get1D(d1);
                ++bins[int(x * 8) * 8 + int(y * 8)];
                sx += x, sy += y, sxx += x * x, syy += y * y, sxy += x * y;
            }
            const double n = 256, cov = sxy / n - sx * sy / (n * n);
            meanCorr += cov / std::sqrt((sxx / n - sx * sx / (n * n)) * (syy / n - sy * sy / (n * n))) / 64;
        }
        double chi2 = 0;
        for (int c : bins) chi2 += (c - 256.0) * (c - 256.0) / 256.0;
        EXPECT_LT(chi2, 103.4) << "dims " << d0 << ", " << d1;
        EXPECT_LT(std::fabs(meanCorr), 0.031) << "dims " << d0 << ", " << d1;
    }
}

// A non-power-of-two count is a prefix of the sequence: stratified at the
// largest power of two below it, and within one point per interval of 1/n of it.
TEST(Sobol, NonPowerOfTwoCountsStayWellDistributed) {
    for (int n : {3, 12, 100, 1000}) {
        std::vector<int> count(n, 0);
        for (int i = 0; i < n; ++i) ++count[size_t(double(Sampler(SamplerKind::Sobol, 3, 9, uint64_t(i)).get1D(5)) * n)];
        // 1-D discrepancy of a prefix of a (0,1)-sequence: at most 2 points per interval of 1/n (powers of two are nets).
        EXPECT_LE(*std::max_element(count.begin(), count.end()), 2) << "n = " << n;
    }
}

TEST(Stratified, EveryStratumOnceForSquareRectangularAndPrimeCounts) {
    for (int n : {16, 32, 7, 1, 100})
        for (uint64_t pixel : {0ull, 42ull})
            for (int dim : {tb::dims::kFilm, tb::dims::camera(1, tb::dims::kDirection)}) {
                int nx = 1;
                for (int d = 1; d * d <= n; ++d)
                    if (n % d == 0) nx = d;
                const int ny = n / nx;
                std::vector<int> cells(n, 0);
                std::vector<float> xs;
                for (int i = 0; i < n; ++i) {
                    Sampler s(SamplerKind::Stratified, 5, pixel, uint64_t(i), n);
                    const tb::Vec2 u = s.get2D(dim);
                    ASSERT_TRUE(u.x >= 0 && u.x < 1 && u.y >= 0 && u.y < 1);
                    ++cells[int(u.y * float(ny)) * nx + int(u.x * float(nx))];
                    xs.push_back(s.get1D(dim + 1));
                }
                for (int c = 0; c < n; ++c) EXPECT_EQ(cells[c], 1) << "n = " << n << " (" << nx << " x " << ny << ") cell " << c;
                EXPECT_TRUE(isStratified1D(xs)) << "n = " << n;
            }
}

TEST(Stratified, PastThePlannedCountOrWithoutOneItIsIndependent) {
    for (uint64_t k : {16ull, 40ull}) {
        Sampler s(SamplerKind::Stratified, 5, 3, k, 16);
        tb::Rng r(5, 3, k);
        EXPECT_EQ(s.get1D(0), r.uniform());
    }
    Sampler s(SamplerKind::Stratified, 5, 3, 2, 0);
    tb::Rng r(5, 3, 2);
    EXPECT_EQ(s.get1D(0), r.uniform());
}

TEST(Samplers, ScramblesDifferBetweenPixelsAndSeeds) {
    for (SamplerKind kind : {SamplerKind::Sobol, SamplerKind::Stratified}) {
        std::set<float> firstOfPixel, firstOfSeed;
        for (uint64_t pixel = 0; pixel < 256; ++pixel) firstOfPixel.insert(Sampler(kind, 1, pixel, 0, 64).get2D(0).x);
        for (uint64_t seed = 0; seed < 256; ++seed) firstOfSeed.insert(Sampler(kind, seed, 7, 0, 64).get2D(0).x);
        // 256 draws of 2^24 values: a repeat has probability < 256^2 / 2^25 = 0.002 per set; allow a few.
        EXPECT_GE(firstOfPixel.size(), 250u) << tb::samplerName(kind);
        EXPECT_GE(firstOfSeed.size(), 250u) << tb::samplerName(kind);
        // Two dimensions of one pixel are scrambled apart too.
        int same = 0;
        for (uint64_t k = 0; k < 64; ++k) same += Sampler(kind, 1, 7, k, 64).get1D(3) == Sampler(kind, 1, 7, k, 64).get1D(4);
        EXPECT_LT(same, 4) << tb::samplerName(kind);
    }
}

TEST(Samplers, NamesRoundTripAndUnknownNamesThrow) {
    for (SamplerKind k : {SamplerKind::Independent, SamplerKind::Stratified, SamplerKind::Sobol})
        EXPECT_EQ(tb::parseSamplerKind(tb::samplerName(k)), k);
    EXPECT_THROW(tb::parseSamplerKind("halton"), std::invalid_argument);
}

// Shirley-Chiu concentric map (1997, eqs. 4-5) evaluated directly, against the
// polar map fed with concentricAsPolar; and uniformity (chi-square, 8 x 8 bins of
// the output, 2^16 points from Rng(17, 0, 0): 63 degrees of freedom, threshold
// 103.4 = the 1e-3 quantile).
TEST(ConcentricMap, PolarMapOfItIsTheConcentricPointAndUniform) {
    tb::Rng rng(17, 0, 0);
    std::vector<int> bins(64, 0);
    const int n = 1 << 16;
    for (int i = 0; i < n; ++i) {
        const tb::Vec2 u{rng.uniform(), rng.uniform()};
        const tb::Vec2 v = tb::concentricAsPolar(u);
        ASSERT_TRUE(v.x >= 0 && v.x < 1 && v.y >= 0 && v.y < 1) << u.x << " " << u.y;
        ++bins[int(v.x * 8) * 8 + int(v.y * 8)];
        const double a = 2.0 * u.x - 1, b = 2.0 * u.y - 1;
        double r, phi;
        if (a * a > b * b) r = a, phi = M_PI / 4 * (b / a);
        else r = b, phi = (b == 0 ? 0 : M_PI / 2 - M_PI / 4 * (a / b));
        const double ex = r * std::cos(phi), ey = r * std::sin(phi);
        const double gx = std::sqrt(double(v.x)) * std::cos(2 * M_PI * v.y), gy = std::sqrt(double(v.x)) * std::sin(2 * M_PI * v.y);
        ASSERT_NEAR(gx, ex, 2e-6) << u.x << " " << u.y;
        ASSERT_NEAR(gy, ey, 2e-6) << u.x << " " << u.y;
    }
    double chi2 = 0;
    for (int c : bins) chi2 += (c - n / 64.0) * (c - n / 64.0) / (n / 64.0);
    EXPECT_LT(chi2, 103.4);
}

// Same bits for 1 and 2 threads, every sampler, every integrator (photon
// tracers with their own Rng; scenes with glass for the specular paths and a
// cloud for the media paths).
TEST(Samplers, BitIdenticalForAnyThreadCount) {
    for (SamplerKind kind : {SamplerKind::Stratified, SamplerKind::Sobol})
        for (const Golden& g : kGolden) {
            const auto scene = tbtest::loadScene(g.scene);
            const auto a = renderSmall(*scene, g.integrator, g.params, kind, 1);
            const auto b = renderSmall(*scene, g.integrator, g.params, kind, 2);
            EXPECT_EQ(filmHash(a.film), filmHash(b.film)) << g.scene << " " << g.integrator << " " << tb::samplerName(kind);
        }
}


// Irradiance at x (normal n) from a one-sided polygon of radiance Le, unoccluded:
// Lambert's formula, E = Le / 2 |sum_i theta_i n . (u_i x u_{i+1}) / |u_i x u_{i+1}||.
double polygonIrradiance(const std::vector<tb::Vec3>& poly, tb::Vec3 x, tb::Vec3 n, double Le) {
    double sum = 0;
    for (size_t i = 0; i < poly.size(); ++i) {
        const tb::Vec3 a = tb::normalize(poly[i] - x), b = tb::normalize(poly[(i + 1) % poly.size()] - x);
        const tb::Vec3 c = tb::cross(a, b);
        const double theta = std::acos(std::clamp(double(tb::dot(a, b)), -1.0, 1.0));
        sum += theta * double(tb::dot(n, c)) / double(tb::length(c));
    }
    return Le / 2 * std::fabs(sum);
}

struct ConvergenceFit {
    double slope, se;
};

// Least-squares slope of log MSE against log N; its standard error by the delta
// method from each point's relative standard error of the MSE (the sample
// variance of the squared errors over pixels x seeds).
ConvergenceFit fitSlope(const std::vector<int>& Ns, const std::vector<std::vector<double>>& sqErr) {
    const size_t K = Ns.size();
    std::vector<double> x(K), y(K), sy(K);
    for (size_t k = 0; k < K; ++k) {
        const auto& e = sqErr[k];
        const double m = std::accumulate(e.begin(), e.end(), 0.0) / double(e.size());
        double v = 0;
        for (double q : e) v += (q - m) * (q - m);
        v /= double(e.size() - 1);
        x[k] = std::log(double(Ns[k])), y[k] = std::log(m), sy[k] = std::sqrt(v / double(e.size())) / m;
    }
    const double xm = std::accumulate(x.begin(), x.end(), 0.0) / double(K);
    double sxx = 0, sxy = 0;
    for (size_t k = 0; k < K; ++k) sxx += (x[k] - xm) * (x[k] - xm), sxy += (x[k] - xm) * y[k];
    double var = 0;
    for (size_t k = 0; k < K; ++k) var += std::pow((x[k] - xm) / sxx, 2) * sy[k] * sy[k];
    return {sxy / sxx, std::sqrt(var)};
}

// Convergence on pixel integrals with a known answer: scene3's floor (R = 0.3)
// lit directly by the fixture (1 m square, Le = 18) seen from above through a
// 4 x 3 image, max bounces 1, pt (light sample + BSDF sample, MIS): each pixel
// is (R / pi) E(x) averaged over its footprint, E by Lambert's formula and the
// footprint by 128 x 128 midpoint quadrature (error far below the MSE at 1024
// spp). The error is measured over the 12 pixels and seeds 1..24 at N = 4 ...
// 1024 spp (powers of two: nets for sobol). Independent must fall as N^-1
// (slope -1 within 4 standard errors of the fit); sobol must fall faster than
// independent by 4 combined standard errors, and be below it at every N by 4
// standard errors of the difference. Measured (this code): independent -0.976
// +- 0.021, sobol -1.125 +- 0.022, MSE ratio 10x at 4 spp and 27-36x from 16 to
// 1024 spp. Sobol's slope stays near -1 because each dimension pair is shuffled
// independently (Burley's padding): the interaction of film position with the
// light point and the BSDF direction is integrated at the Monte Carlo rate;
// only each pair's own part gets the net's rate.
TEST(Convergence, SobolErrorFallsFasterThanIndependentOnADirectLightPixelIntegral) {
    const auto scene = tbtest::loadScene("scene3.geom");
    tb::CameraParams cp;
    cp.lookfrom = {0.4f, 1.4f, 0.3f}, cp.lookat = {0.4f, 0.0f, 0.3f}, cp.vup = {0, 0, 1}, cp.vfovDeg = 30;
    const int W = 4, H = 3;
    const tb::Camera camera(cp, W, H);
    const std::vector<tb::Vec3> fixture = {{-0.5f, 2.8f, -0.5f}, {0.5f, 2.8f, -0.5f}, {0.5f, 2.8f, 0.5f}, {-0.5f, 2.8f, 0.5f}};
    std::vector<double> exact(W * H, 0.0);
    const int Q = 128;
    for (int py = 0; py < H; ++py)
        for (int px = 0; px < W; ++px) {
            double sum = 0;
            for (int j = 0; j < Q; ++j)
                for (int i = 0; i < Q; ++i) {
                    const tb::Ray r = camera.generateRay(float(px) + (float(i) + 0.5f) / Q, float(py) + (float(j) + 0.5f) / Q);
                    ASSERT_LT(r.d.y, 0);
                    const tb::Vec3 x = r.o + r.d * (-r.o.y / r.d.y);
                    ASSERT_LT(std::max(std::fabs(x.x), std::fabs(x.z)), 3.0f);  // on the floor
                    sum += 0.3 / M_PI * polygonIrradiance(fixture, x, {0, 1, 0}, 18.0);
                }
            exact[py * W + px] = sum / (Q * Q);
        }
    const std::vector<int> Ns = {4, 16, 64, 256, 1024};
    std::map<SamplerKind, ConvergenceFit> fits;
    std::map<SamplerKind, std::vector<std::vector<double>>> errors;
    for (SamplerKind kind : {SamplerKind::Independent, SamplerKind::Sobol}) {
        std::vector<std::vector<double>> sqErr(Ns.size());
        for (uint64_t seed = 1; seed <= 24; ++seed) {
            tb::RenderContext ctx{*scene, camera, 1, {}, seed};
            auto pt = tb::makeIntegrator("pt", tb::ParamMap::fromStrings({}));
            tb::RenderSettings rs;
            rs.spp = Ns.back();
            rs.threads = 1;
            rs.sampler = kind;
            tb::render(ctx, *pt, rs, [&](const tb::Film& film, int64_t spp, double) {
                const auto it = std::find(Ns.begin(), Ns.end(), int(spp));
                if (it == Ns.end()) return;
                const std::vector<float> img = film.image(0, spp);
                for (int p = 0; p < W * H; ++p) sqErr[it - Ns.begin()].push_back(std::pow(double(img[p]) - exact[p], 2));
            });
        }
        fits[kind] = fitSlope(Ns, sqErr);
        errors[kind] = sqErr;
        for (size_t k = 0; k < Ns.size(); ++k)
            std::printf("%s N=%d MSE %.4g\n", tb::samplerName(kind), Ns[k],
                        std::accumulate(sqErr[k].begin(), sqErr[k].end(), 0.0) / double(sqErr[k].size()));
        std::printf("%s slope %.3f +- %.3f\n", tb::samplerName(kind), fits[kind].slope, fits[kind].se);
    }
    const ConvergenceFit ind = fits[SamplerKind::Independent], sob = fits[SamplerKind::Sobol];
    EXPECT_LE(std::fabs(ind.slope + 1), 4 * ind.se) << "independent slope " << ind.slope << " +- " << ind.se;
    EXPECT_LT(sob.slope, ind.slope - 4 * std::hypot(ind.se, sob.se)) << "sobol " << sob.slope << " vs independent " << ind.slope;
    for (size_t k = 0; k < Ns.size(); ++k) {
        double m[2], se2 = 0;
        int i = 0;
        for (SamplerKind kind : {SamplerKind::Independent, SamplerKind::Sobol}) {
            const auto& e = errors[kind][k];
            m[i] = std::accumulate(e.begin(), e.end(), 0.0) / double(e.size());
            double v = 0;
            for (double q : e) v += (q - m[i]) * (q - m[i]);
            se2 += v / double(e.size() - 1) / double(e.size());
            ++i;
        }
        EXPECT_GT(m[0] - m[1], 4 * std::sqrt(se2)) << "N = " << Ns[k] << ": MSE independent " << m[0] << " sobol " << m[1];
    }
}

}  // namespace
