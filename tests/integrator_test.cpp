// Correctness of every registered integrator: closed-form furnaces, agreement
// between estimators, numerical stability on every seed scene, light leaks,
// and determinism across thread counts.
//
// Statistical tolerances: block means are compared with a z-test whose
// standard error is estimated from the per-pass values of the same render
// (passes are i.i.d.), with a Bonferroni correction for the number of blocks:
// family-wise false-alarm rate 1e-3 per test case. Seeds are fixed (RenderSpec
// default 7), so a run is reproducible. Each test also checks that its standard
// error is small enough for the comparison to mean something.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/scene/bsdf.h"
#include "core/scene/camera.h"
#include "core/sampling/sampling.h"
#include "tests/test_util.h"

namespace {

using tbtest::BlockImage;
using tbtest::RenderSpec;

constexpr double kAlpha = 1e-3;

// Every block of `b` within z_Bonferroni standard errors (plus `bias` for a
// known truncation bound) of `expected`.
void expectBlocksNear(const BlockImage& b, double expected, double bias, const std::string& what, double imageBias = -1,
                      double seFactor = 1) {
    if (imageBias < 0) imageBias = bias;
    int m = 0;
    for (int p : b.pixels) m += p > 0;
    const double z = tbtest::bonferroniT(kAlpha, m, b.dof);
    for (size_t k = 0; k < b.mean.size(); ++k) {
        if (b.pixels[k] == 0) continue;
        // 1e-6 relative floor: float rounding of the accumulated samples.
        const double se = std::max(seFactor * b.stderr_[k], 1e-6 * expected);
        EXPECT_LE(std::fabs(b.mean[k] - expected), z * se + bias)
            << what << " block " << k << ": mean " << b.mean[k] << " expected " << expected << " stderr " << se << " z " << z;
    }
    // 4 sigma (Student's t at the same tail, 6.3e-5, for chain groups).
    const double zImage = b.dof > 0 ? tbtest::bonferroniT(6.3e-5, 1, b.dof) : 4.0;
    EXPECT_LE(std::fabs(b.imageMean - expected), zImage * std::max(seFactor * b.imageStderr, 1e-6 * expected) + imageBias)
        << what << ": image mean " << b.imageMean << " expected " << expected << " stderr " << b.imageStderr;
}

double medianRelativeStderr(const BlockImage& b) {
    std::vector<double> r;
    for (size_t k = 0; k < b.mean.size(); ++k)
        if (b.pixels[k] > 0 && b.mean[k] > 0) r.push_back(b.stderr_[k] / b.mean[k]);
    std::sort(r.begin(), r.end());
    return r.empty() ? 1.0 : r[r.size() / 2];
}

// Registry names, and variants "name:key=value" of an integrator with one
// parameter set: the choices for directly seen emission get the
// furnaces, stability and determinism tests too. "name@sampler" renders with
// that sampler (core/sampling/sampler.h; without one, RenderSpec's independent, whose
// passes are i.i.d.: the product's default is sobol).
void setIntegrator(RenderSpec& rs, std::string variant) {
    if (const size_t at = variant.find('@'); at != std::string::npos) {
        rs.sampler = tb::parseSamplerKind(variant.substr(at + 1));
        variant.resize(at);
    }
    const size_t colon = variant.find(':');
    rs.integrator = variant.substr(0, colon);
    // "name:k1=v1,k2=v2": the parameters after the colon, comma-separated.
    for (size_t at = colon; at != std::string::npos;) {
        const size_t next = variant.find(',', at + 1);
        rs.params.push_back(variant.substr(at + 1, next == std::string::npos ? std::string::npos : next - at - 1));
        at = next;
    }
}
std::string baseName(const std::string& variant) { return variant.substr(0, variant.find_first_of(":@")); }
// Standard errors come from per-pass values, i.i.d. for the independent
// sampler. Passes of stratified and sobol are dependent (one scrambled set per
// pixel): their sample variance still estimates the per-sample variance
// sigma^2, but the mean's variance is at most sigma^2 / (n - 1) for jittered /
// Latin-hypercube padding and at most 2 sigma^2 / n for a scrambled (0,m,2)-net
// in base 2 (Owen 1997, "Monte Carlo variance of scrambled net quadrature",
// Gamma <= (b / (b - 1))^(s - 1) with b = s = 2). The tests scale the
// per-pass standard error by the square root of that bound.
double samplerSeFactor(const std::string& variant) {
    const size_t at = variant.find('@');
    if (at == std::string::npos) return 1;
    return variant.substr(at + 1) == "sobol" ? std::sqrt(2.0) : 1.0;
}
// Integrators with each sampler but independent (the default: the Registry
// cases): photon mappers or the others. (The photon mappers' light_paths=power
// is the Photon variants', with the independent sampler: their photons and
// the image-driven estimate draw from their own Rng streams, never from the
// sampler, and their camera paths do not read light_paths, so power with
// each sampler would run the code these two cover, nothing more.)
std::vector<std::string> samplerVariants(bool photonMappers) {
    std::vector<std::string> v;
    for (const char* s : {"stratified", "sobol"})
        for (const std::string& n : tb::integratorNames())
            if ((n == "pm" || n == "ppm" || n == "vpm") == photonMappers &&
                tb::partOf(tb::integratorInfo(n), tb::PartKind::Sampler).applies)
                v.push_back(n + "@" + s);
    return v;
}
std::string testName(std::string variant) {
    for (char& ch : variant)
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
    return variant;
}
// (bdpt's defaults are emission=footprint mis=balance vmis=true: the registry cases.)
const std::vector<std::string> kEmissionVariants = {"bdpt:emission=camera", "bdpt:emission=veach",
                                                    "bdpt:emission=light",  "bdpt:mis=power",
                                                    "bdpt:vmis=false",
                                                    "lt:emission=camera",   "lt:emission=veach",
                                                    "lt:emission=footprint"};

// Photon-mapper variants beside their registry defaults.
// (ppm's default is estimate=gather; vpm's estimator=collision radius=knn;
// all three light_paths=image: the furnaces have six luminaires, so the
// defaults test the image-driven emission and these the power one.)
const std::vector<std::string> kPhotonVariants = {"ppm:estimate=nee",   "ppm:estimate=photons",
                                                  "ppm:radius=pixel,estimate=nee", "vpm:radius=shrinking",
                                                  "vpm:radius=shrinking,estimator=beam",
                                                  "pm:light_paths=power", "ppm:light_paths=power",
                                                  "vpm:light_paths=power"};
// vcm's and bpm's variants beside their defaults (mode=vcm, mis=balance, index=grid, merge=first,
// vmis=true, emission=footprint, light_sampler=spatial, light_paths=image, merge_choice=moments;
// bpm's nee=true, light_sampler=spatial, light_paths=image): the light choices one at a time and
// both by power (s = 1 reusing the light subpath's vertex 0), and bpm without next-event estimation. vcm's merge_choice=moments decides after pass 16: the furnaces' 32
// and 64 spp see both phases; checker with merge=all needs the light side's eta = 0 sums. The
// merging keys (mis=power's merge weights, index, merge=all) with merge_choice=always: under
// moments no pass of a furnace merges into the image. camis (correlation-aware merges) with
// merge=all, where its c_i moves merges behind the visible point. light_subpaths=2: twice the
// light subpaths of a pass merged (and in vcm splatted to the camera), the MIS counting them.
const std::vector<std::string> kMergingVariants = {"vcm:mode=vc",      "vcm:mis=power,merge_choice=always", "vcm:index=flann,merge_choice=always",
                                                   "vcm:merge=all,merge_choice=always", "vcm:merge=all,merge_choice=always,camis=true",
                                                   "bpm:merge=all,camis=true", "vcm:merge_choice=always,light_subpaths=2", "bpm:light_subpaths=2",
                                                   "vcm:vmis=false",   "vcm:emission=veach", "bpm:index=flann", "bpm:merge=all",
                                                   "vcm:light_sampler=power", "vcm:light_paths=power",
                                                   "vcm:light_sampler=power,light_paths=power", "bpm:light_paths=power", "bpm:light_sampler=power", "bpm:nee=false",
                                                   "vcm:merge_choice=always", "vcm:merge_choice=checker,merge=all"};

class AllIntegrators : public testing::TestWithParam<std::string> {};

// Density-estimation bias of the photon mappers in the furnaces (both are the
// 6 x 3 x 6 m box, every surface R = 0.5). The photon estimate is unbiased on a
// locally uniform photon density (integrators/photon/density.h: the k-th neighbour
// defines the radius and is left out), and the furnace's density is uniform on
// each face, so the only bias is the kernel's edge darkening: at distance
// s < r from an edge the disc loses the segment beyond it, on average 2 / (3 pi)
// = 0.212 of the box kernel's weight over the band 0 <= s < r (less for cone and
// Epanechnikov, which weigh the centre more). The band is a fraction
// (perimeters x r) / area = 120 r / 144 of the box's surface. Bounds, as a
// fraction of the photon-estimated term `photonTerm`:
//   image mean: gather points spread over the surfaces by area: 0.833 r x 0.212;
//   a block:    all of its gather points in the band: 0.212.
// r is the largest radius used: pm's max_radius (0.3 m at the defaults: 5.3%
// for the image), ppm's initial radius (0.06 m: 1.06%), twice that where ppm
// gathers (its global map's radius, integrators/photon/photon_mapper.cpp),
// vcm's and bpm's r_1 (0.06 m); their merges may carry all but the emission.
struct PhotonBias {
    double block = 0, image = 0;
};
PhotonBias photonBiasBound(const std::string& variant, double photonTerm) {
    const std::string integrator = baseName(variant);
    const bool gather = integrator == "ppm" && variant.find("estimate=") == std::string::npos;
    // vpm reads its surface map at the first diffuse hit with pm's default radius cap.
    // vcm and bpm merge with a box kernel of radius r_1 = 0.06 m at the first pass (smaller later).
    const bool merges = integrator == "bpm" || (integrator == "vcm" && variant.find("mode=vc") == std::string::npos);
    const double r = integrator == "pm" || integrator == "vpm" ? 0.3
                     : integrator == "ppm"                     ? (gather ? 0.12 : 0.06)
                     : merges                                  ? 0.06
                                                               : 0.0;
    if (r == 0) return {};
    const double meanLoss = 2 / (3 * 3.14159265358979);
    return {meanLoss * photonTerm, 120.0 / 144.0 * r * meanLoss * photonTerm};
}

// scene0: every surface l 0.5 0.25, so L = 0.25 sum_{k=0..N} 0.5^k = 0.5 (1 - 0.5^(N+1))
// in every pixel for N levels of reflection (SCENES.md).
void scene0Furnace(const std::string& variant);
TEST_P(AllIntegrators, Scene0FurnaceMatchesClosedForm) { scene0Furnace(GetParam()); }
// The photon mappers with each sampler (their camera paths draw from it; photons
// keep their own Rng): the scene0 furnace only, for time.
class PhotonMappersWithSamplers : public testing::TestWithParam<std::string> {};
TEST_P(PhotonMappersWithSamplers, Scene0FurnaceMatchesClosedForm) { scene0Furnace(GetParam()); }
void scene0Furnace(const std::string& variant) {
    const auto scene = tbtest::loadScene("scene0.geom");
    for (int N : {1, 5, 18}) {
        RenderSpec rs;
        setIntegrator(rs, variant);
        rs.maxBounces = N;
        rs.spp = 32;
        const BlockImage b = tbtest::renderBlocks(*scene, rs);
        const double expected = 0.5 * (1 - std::pow(0.5, N + 1));
        ASSERT_LT(b.imageStderr, 0.01 * expected) << "test too noisy to detect a 1% bias";
        // Photon mappers: pm, vpm and ppm (but estimate=photons) estimate emission and
        // one direct bounce (0.375) without photons; ppm estimate=photons only the emission (0.25).
        const std::string base = baseName(variant);
        const bool directByLightSampling = base != "ppm" || variant.find("estimate=photons") == std::string::npos;
        const PhotonBias pb = photonBiasBound(variant, expected - (directByLightSampling ? std::min(expected, 0.375) : 0.25));
        expectBlocksNear(b, expected, pb.block, variant + " N=" + std::to_string(N), pb.image, samplerSeFactor(variant));
        EXPECT_EQ(b.stats.counters.invalidSamples, 0u);
    }
}

// scene0's material around a glass sphere and a mirror sphere of reflectance 1:
// specular surfaces conserve energy, so the image stays uniform at 0.5 in the
// limit. With N = 20 levels, truncation removes at most 0.5 * 0.5^(21 - K) for
// paths with K specular events; we allow K <= 8: bias bound 6.2e-5.
// The light tracer cannot see a specular surface next to the eye: for it we
// test the pixels whose first hit is diffuse (which still see light that went
// through the glass, so the adjoint 1/eta^2 handling is exercised).
TEST_P(AllIntegrators, GlassAndMirrorFurnaceStaysUniform) {
    std::string text =
        std::string(tbtest::kFurnaceRoom) +
        "s 0.6 0.8 0.2 0.6 t 1.5\n"
        "s -1.0 1.0 0.9 0.6 s 1\n";
    const auto scene = tbtest::loadScene(text, true);
    RenderSpec rs;
    setIntegrator(rs, GetParam());
    rs.maxBounces = 20;
    rs.spp = baseName(GetParam()) == "bdpt" ? 24 : 64;
    std::vector<char> mask;
    if (baseName(GetParam()) == "lt") {
        mask = tbtest::nonDeltaFirstHitMask(*scene, rs.width, rs.height);
        rs.mask = &mask;
    }
    const BlockImage b = tbtest::renderBlocks(*scene, rs);
    ASSERT_LT(b.imageStderr, 0.005);
    // Photon mappers: everything but directly seen emission (0.25) may come from photons.
    const PhotonBias pb = photonBiasBound(GetParam(), 0.25);
    expectBlocksNear(b, 0.5, 6.2e-5 + pb.block, GetParam() + " glass+mirror furnace", 6.2e-5 + pb.image,
                     samplerSeFactor(GetParam()));
    EXPECT_EQ(b.stats.counters.invalidSamples, 0u);
}

INSTANTIATE_TEST_SUITE_P(Registry, AllIntegrators, testing::ValuesIn(tb::integratorNames()),
                         [](const auto& info) { return info.param; });
INSTANTIATE_TEST_SUITE_P(Emission, AllIntegrators, testing::ValuesIn(kEmissionVariants),
                         [](const auto& info) { return testName(info.param); });
INSTANTIATE_TEST_SUITE_P(Photon, AllIntegrators, testing::ValuesIn(kPhotonVariants),
                         [](const auto& info) { return testName(info.param); });
INSTANTIATE_TEST_SUITE_P(Merging, AllIntegrators, testing::ValuesIn(kMergingVariants),
                         [](const auto& info) { return testName(info.param); });
INSTANTIATE_TEST_SUITE_P(Samplers, AllIntegrators, testing::ValuesIn(samplerVariants(false)),
                         [](const auto& info) { return testName(info.param); });
INSTANTIATE_TEST_SUITE_P(Samplers, PhotonMappersWithSamplers, testing::ValuesIn(samplerVariants(true)),
                         [](const auto& info) { return testName(info.param); });

// bdpt and lt converge to pt's image: per-block z-test of the difference,
// se = sqrt(se_a^2 + se_b^2), Bonferroni over blocks, alpha 1e-3 per pair.
// One case per scene: pt's reference is rendered once (its seed and size are
// the same for every pair, so it is the same image) and each estimator of the
// scene is compared with it in turn, with its own seed, as a pair of its own.
struct AgreementCase {
    std::string scene;
    std::vector<std::string> integrators;
};

void PrintTo(const AgreementCase& c, std::ostream* os) {
    *os << c.scene;
    for (const auto& i : c.integrators) *os << " " << i;
}

class Agreement : public testing::TestWithParam<AgreementCase> {};

// Each block's difference within the Bonferroni z (alpha 1e-3 per pair) of
// se = sqrt(se_ref^2 + (f se_b)^2), and the image mean the same way; prints the worst block's z.
void expectAgreement(const BlockImage& b, const BlockImage& ref, double f, const std::string& what, const char* refName) {
    int m = 0;
    for (int p : b.pixels) m += p > 0;
    const double z = tbtest::bonferroniT(kAlpha, m + 1, tbtest::comparisonDof(b.dof, ref.dof));
    double worst = 0;
    for (size_t k = 0; k < b.mean.size(); ++k) {
        if (b.pixels[k] == 0) continue;
        const double se = std::hypot(ref.stderr_[k], f * b.stderr_[k]);
        worst = std::max(worst, std::fabs(b.mean[k] - ref.mean[k]) / se);
        EXPECT_LE(std::fabs(b.mean[k] - ref.mean[k]), z * se)
            << what << " block " << k << ": " << b.mean[k] << " vs " << refName << " " << ref.mean[k] << " se " << se;
    }
    std::printf("%s: worst block z %.2f (bound %.2f), image %.5f vs %s %.5f\n", what.c_str(), worst, z, b.imageMean, refName,
                ref.imageMean);
    EXPECT_LE(std::fabs(b.imageMean - ref.imageMean), z * std::hypot(ref.imageStderr, f * b.imageStderr))
        << what << " image mean " << b.imageMean << " vs " << refName << " " << ref.imageMean;
}
std::string agreementName(const testing::TestParamInfo<AgreementCase>& info) {
    std::string s = info.param.scene.substr(0, info.param.scene.find('.'));
    if (s == "glass-lamp") s = "glassLamp";
    return s;
}

// A luminaire inside a glass sphere, in scene3's room: light paths start in
// glass and refract out (importance: no 1/eta^2), camera paths refract in
// (radiance: 1/eta^2). With either scaling applied in the wrong mode the
// estimators disagree by eta^2 = 2.25; in the seed scenes every refracted
// path enters and leaves the glass, so the factors cancel there.
const char* kGlassLamp =
    "q -3 0 -3  -3 0 3  3 0 3  3 0 -3  d 0.3\n"
    "q -3 3 -3  3 3 -3  3 3 3  -3 3 3  d 0.7\n"
    "q -3 0 -3  3 0 -3  3 3 -3  -3 3 -3  d 0.7\n"
    "q -3 0 3  -3 3 3  3 3 3  3 0 3  d 0.7\n"
    "q -3 0 -3  -3 3 -3  -3 3 3  -3 0 3  d 0.7\n"
    "q 3 0 -3  3 0 3  3 3 3  3 3 -3  d 0.7\n"
    "s 0 1.6 0 0.6 t 1.5\n"
    "s 0 1.6 0 0.3 l 0.5 20\n";

// One estimator against pt's reference (ref: every pixel; refMasked: the
// pixels whose first hit is not a delta surface, for lt).
void expectConvergesToPathTracer(const tb::Scene& scene, const AgreementCase& c, const std::string& integrator,
                                 const BlockImage& ref, const BlockImage& refMasked, const std::vector<char>& mask) {
    RenderSpec rs;
    rs.block = 12;
    const bool lt = baseName(integrator) == "lt";
    if (lt) rs.mask = &mask;
    setIntegrator(rs, integrator);
    rs.seed = 11;
    rs.spp = baseName(integrator) == "bdpt" ? 1024 : 2048;
    const BlockImage b = tbtest::renderBlocks(scene, rs);
    ASSERT_LT(medianRelativeStderr(b), 0.01) << integrator << " too noisy";
    expectAgreement(b, lt ? refMasked : ref, samplerSeFactor(integrator), c.scene + " " + integrator, "pt");
}

TEST_P(Agreement, ConvergesToPathTracer) {
    const auto& c = GetParam();
    const bool inline_ = c.scene == "glass-lamp";
    const auto scene = tbtest::loadScene(inline_ ? kGlassLamp : c.scene, inline_);
    RenderSpec rs;
    rs.block = 12;
    rs.spp = 2048;
    const std::vector<char> mask = tbtest::nonDeltaFirstHitMask(*scene, rs.width, rs.height);
    rs.integrator = "pt";
    const std::vector<BlockImage> refs = tbtest::renderBlocksMasks(*scene, rs, {nullptr, &mask});
    // Power: the median block must be known to 1% so that a bias of a few percent
    // fails. (The image mean itself may be noisy where a small luminaire is seen.)
    ASSERT_LT(medianRelativeStderr(refs[0]), 0.01) << "reference too noisy";
    ASSERT_LT(medianRelativeStderr(refs[1]), 0.01) << "reference too noisy (lt's pixels)";
    for (const std::string& integrator : c.integrators) {
        SCOPED_TRACE(c.scene + " " + integrator);
        expectConvergesToPathTracer(*scene, c, integrator, refs[0], refs[1], mask);
    }
}

// (scene, the estimators compared with pt there.)
// ptmis's three estimators of direct light: light sampling on the 0.1 m
// fixture (scene4), BSDF sampling under scene2's emitting ceiling, MIS through
// scene5's glass sphere. vcm's merges and connections with light starting
// inside glass (merging's edge bias is below this test's resolution, as in
// AgreesWithBdpt). The samplers against pt with the independent sampler: pt,
// bdpt and lt on scene3 (diffuse) and scene5 (glass sphere on the floor); lt
// with stratified is left out for time (its light paths take the same
// dimensions as bdpt's). The emission choices where they matter: scene2's
// ceiling seen directly and in the mirror, scene4's 0.1 m fixture seen edge-on.
INSTANTIATE_TEST_SUITE_P(Scenes, Agreement,
                         testing::Values(AgreementCase{"scene2.geom", {"ptmis:strategy=bsdf", "bdpt", "lt", "bdpt:emission=veach",
                                                                       "bdpt:emission=camera", "lt:emission=camera"}},
                                         AgreementCase{"scene3.geom", {"bdpt", "lt", "bdpt@sobol", "lt@sobol", "pt@stratified",
                                                                       "bdpt@stratified"}},
                                         AgreementCase{"scene4.geom", {"ptmis:strategy=light", "bdpt", "lt", "bdpt:mis=power",
                                                                       "lt:emission=footprint", "bdpt:vmis=false"}},
                                         AgreementCase{"scene5.geom", {"ptmis", "bdpt", "lt", "pt@sobol"}},
                                         AgreementCase{"scene6.geom", {"bdpt", "lt"}},
                                         AgreementCase{"glass-lamp", {"bdpt", "lt", "vcm"}}),
                         agreementName);
// vcm's modes against a long bdpt (the default), per block as above, with no
// allowance for bias. mode=vc is unbiased. vcm and bpm merge with a box
// kernel whose radius shrinks from r_1 (0.06 m here; r_512 = 0.028 m): their
// only bias is the disc's part beyond a surface's edge (the normal test keeps
// the other wall's vertices out), so the test says that at this budget it is
// below the blocks' resolution (a missing factor in a merge or its weight is
// not). S D S light (scene5's floor seen through the sphere) bdpt barely
// samples: pixels whose first hit is glass are left out.
// One case per scene: bdpt's reference is rendered once and each estimator
// of the scene is compared with it as a pair of its own (alpha 1e-3 per pair).
class AgreesWithBdpt : public testing::TestWithParam<AgreementCase> {};
void expectAgreesWithBdpt(const std::string& sceneName, const std::vector<std::string>& integrators, uint64_t seed);
TEST_P(AgreesWithBdpt, PerBlock) { expectAgreesWithBdpt(GetParam().scene, GetParam().integrators, 13); }
void expectChainsAgreeWithBdpt(const tb::Scene& scene, const std::string& sceneName, const std::string& method,
                               const BlockImage& ref, const std::vector<char>& mask);
void expectAgreesWithBdptRef(const tb::Scene& scene, const std::string& sceneName, const std::string& integrator, uint64_t seed,
                             const BlockImage& ref, const std::vector<char>& mask) {
    if (tb::integratorInfo(baseName(integrator)).caps.correlatedPasses)
        return expectChainsAgreeWithBdpt(scene, sceneName, integrator, ref, mask);
    RenderSpec rs;
    rs.block = 12;
    rs.mask = &mask;
    setIntegrator(rs, integrator);
    rs.seed = seed;
    rs.spp = baseName(integrator) == "bpm" ? 1024 : 512;  // bpm: no connections beside s = 0 and 1, noisier
    const BlockImage b = tbtest::renderBlocks(scene, rs);
    ASSERT_LT(medianRelativeStderr(b), 0.01) << integrator << " too noisy";
    expectAgreement(b, ref, 1.0, sceneName + " " + integrator, "bdpt");
}
void expectAgreesWithBdptOn(const tb::Scene& scene, const std::string& sceneName, const std::vector<std::string>& integrators,
                            uint64_t seed);
void expectAgreesWithBdpt(const std::string& sceneName, const std::vector<std::string>& integrators, uint64_t seed) {
    expectAgreesWithBdptOn(*tbtest::loadScene(sceneName), sceneName, integrators, seed);
}
void expectAgreesWithBdptOn(const tb::Scene& scene, const std::string& sceneName, const std::vector<std::string>& integrators,
                            uint64_t seed) {
    RenderSpec rs;
    rs.block = 12;
    rs.spp = 1024;
    rs.integrator = "bdpt";
    std::vector<char> mask = tbtest::nonDeltaFirstHitMask(scene, rs.width, rs.height);
    rs.mask = &mask;
    const BlockImage ref = tbtest::renderBlocks(scene, rs);
    ASSERT_LT(medianRelativeStderr(ref), 0.01) << "reference too noisy";
    for (const std::string& integrator : integrators) {
        SCOPED_TRACE(sceneName + " " + integrator);
        expectAgreesWithBdptRef(scene, sceneName, integrator, seed, ref, mask);
    }
}
// The Markov chains against bdpt (the reference, mask and blocks above) on
// scene3 (diffuse, one fixture), scene4 (its 0.1 m fixture) and scene5 (the
// glass sphere's caustic; the floor seen through it is left out by the mask
// as for vcm), seeds 13 (pssmlt) and 17 (mmlt), 1280 passes of 4 mutations
// per pixel. The errors come from 32 independent groups of chains
// (test_util.h), each with its own bootstrap and b, so the t-test (31
// degrees of freedom) holds at any budget: a chain that has not mixed (stuck
// in one mode, or a start-up transient) shows as a group spread or as a
// bias. Power: the median block known to 2% (tests/README), so a bias of 10%
// fails; and the error falls as the mutations grow (below).
void expectChainsAgreeWithBdpt(const tb::Scene& scene, const std::string& sceneName, const std::string& method,
                               const BlockImage& ref, const std::vector<char>& mask) {
    RenderSpec rs;
    rs.block = 12;
    rs.mask = &mask;
    setIntegrator(rs, method);
    rs.seed = baseName(method) == "pssmlt" ? 13 : 17;
    rs.spp = 320;
    const BlockImage early = tbtest::renderBlocks(scene, rs);
    rs.spp = 1280;
    const BlockImage b = tbtest::renderBlocks(scene, rs);
    ASSERT_LT(medianRelativeStderr(b), 0.02) << method << " too noisy: " << medianRelativeStderr(b);
    expectAgreement(b, ref, 1.0, sceneName + " " + method, "bdpt");
    // The error falls with mutations as an estimate's should: the blocks'
    // variances summed, at 320 and at 1280 passes, in the ratio 4 at least.
    // Each block's variance estimate has 31 degrees of freedom (relative sd
    // 25%), so the sum over m blocks has sd 0.25 / sqrt(m) of it and the ratio
    // about sqrt(2) times that (sd): 4 (1 - 4 sd) is the bound. A chain that
    // does not mix, or a b that does not improve, keeps its error (measured
    // with b fixed after the bootstrap: ratio 1.03-1.9). Faster is allowed:
    // what is left of the chains' start fades faster than 1 / mutations
    // (measured 2.9-6.2).
    double v1 = 0, v4 = 0;
    int m = 0;
    for (size_t k = 0; k < b.mean.size(); ++k)
        if (b.pixels[k] > 0) v1 += early.stderr_[k] * early.stderr_[k], v4 += b.stderr_[k] * b.stderr_[k], ++m;
    const double ratio = v1 / v4, sd = std::sqrt(2.0) * std::sqrt(2.0 / 31) / std::sqrt(double(m));
    std::printf("%s %s: variance ratio 320 -> 1280 passes %.2f (at least %.2f)\n", sceneName.c_str(), method.c_str(), ratio,
                4 * (1 - 4 * sd));
    EXPECT_GT(ratio, 4 * (1 - 4 * sd)) << method << ": the error does not fall with mutations";
}

// Merging switched on and off per 16 x 16 block (merge_choice.h) must not
// bias: a fixed checkerboard (with merge=first, and with merge=all, whose
// light-side sums differ with eta), and merging everywhere; the choice from
// moments (vcm's default) below, where merges pay (MergeChoice tests). The
// agreement blocks (12 x 12) are finer than the choice's, so a block whose
// flag is wrongly applied to its t = 1 splats or its merges shows. And on
// scene3 one run of both new keys, with merge=all (where camis's c_i moves
// merges behind the visible point): three light subpaths per pixel (their
// splats each a third, t = 1 counted 3x) and every weight in the explicit
// form with its c_i.
INSTANTIATE_TEST_SUITE_P(Vcm, AgreesWithBdpt,
                         testing::Values(AgreementCase{"scene3.geom", {"vcm:mode=vc", "vcm", "bpm", "vcm:merge_choice=checker",
                                                                       "vcm:merge=all,merge_choice=always,camis=true,light_subpaths=3", "pssmlt", "mmlt"}},
                                         AgreementCase{"scene4.geom", {"pssmlt", "mmlt"}},
                                         AgreementCase{"scene5.geom", {"vcm:mode=vc", "vcm", "bpm", "vcm:merge=all,merge_choice=always",
                                                                       "vcm:merge_choice=checker", "vcm:merge=all,merge_choice=checker",
                                                                       "vcm:merge_choice=always", "pssmlt", "mmlt"}}),
                         agreementName);
// The light parts (light_sampler for s = 1, light_paths=image) where there is
// a choice: scene8's four lights and scene10's hundred (bdpt with the same
// defaults), and on scene8 vcm's own code in every pass (merge_choice=always:
// under its default, bdpt's code renders all but the 8 measured passes,
// which dilutes a fault of vcm's own 64x). bpm with next-event estimation
// (its default) agrees on both:
// without it (nee=false) its merges' bias on scene8 (chair legs and table
// edges within r) was above this test's resolution, and bpm was compared
// with itself there (light paths by the image against by power). A light
// pmf left out of the fresh s = 1 vertex's pL[0] (mutation: its pdfFwd the
// light sampler's) fails bpm here (worst block z 25 on scene8, 4.7 on
// scene10) and vcm with merge_choice=always (z 107 on scene8); the default
// vcm and the furnaces (six luminaires of one size) do not see it.
INSTANTIATE_TEST_SUITE_P(VcmLights, AgreesWithBdpt,
                         testing::Values(AgreementCase{"scene8.geom", {"vcm", "vcm:merge_choice=always", "bpm"}},
                                         AgreementCase{"scene10.geom", {"vcm", "bpm"}}),
                         agreementName);

// A render through the registry with the integrator's own report.
struct RunWithStats {
    std::vector<float> image;
    tb::IntegratorStats stats;
};
RunWithStats renderWithStats(const tb::Scene& scene, const std::vector<std::string>& params, int width, int height,
                             int spp, int threads, uint64_t seed, const char* name = "vcm") {
    const tb::Camera camera(tb::CameraParams{}, width, height);
    tb::RenderContext ctx{scene, camera, 5, {}, seed};
    auto integrator = tb::makeIntegrator(name, tb::ParamMap::fromStrings(params));
    tb::RenderSettings settings;
    settings.spp = spp;
    settings.threads = threads;
    settings.sampler = tb::SamplerKind::Independent;
    const auto out = tb::render(ctx, *integrator, settings);
    RunWithStats r{out.film.image(0, out.stats.spp), {}};
    integrator->reportStats(r.stats);
    return r;
}

// scene5 with its glass sphere moved toward the camera, filling most of the
// view (centre 1.3 1 -1.4, radius 1): the floor and the caustic seen through
// it are S D S paths for the eye, where merges pay (96 x 72, 4 s, seeds 2-5:
// vcm with merges everywhere 1.74x bdpt's relMSE efficiency, by the pixels'
// variance over the seeds). On scene5 itself the moments choice merges
// nowhere (its folds' gains 0.78-0.87 at 96 x 72, merge_choice.h).
std::string scene5BigSphere() {
    std::ifstream in(tb::resolveScenePath("scene5.geom"));
    std::stringstream text;
    text << in.rdbuf();
    std::string s = text.str();
    const std::string sphere = "s 0 1 0 1  t 1.5", moved = "s 1.3 1 -1.4 1  t 1.5";
    const size_t at = s.find(sphere);
    if (at == std::string::npos) return "";
    return s.replace(at, sphere.size(), moved);
}

// The moments choice where merges pay (scene5BigSphere) at the agreement
// tests' size (48 x 36, seed 2, independent sampler; the choice after pass 16
// does not depend on the spp): some blocks merge and some do not, the folds
// agree (each one's choice gains on the other), and the image still agrees
// with bdpt per block.
TEST(MergeChoice, MixesWhereMergesPayAndAgreesWithBdpt) {
    const std::string text = scene5BigSphere();
    ASSERT_FALSE(text.empty()) << "scene5.geom's sphere line changed";
    const auto scene = tbtest::loadScene(text, true);
    const RunWithStats r = renderWithStats(*scene, {"merge_choice=moments"}, 48, 36, 17, 0, 2);
    EXPECT_EQ(r.stats.numbers.at("merge_choice_passes_measured"), 8.0);
    EXPECT_EQ(r.stats.numbers.at("merge_choice_blocks"), 9.0);
    const double merging = r.stats.numbers.at("merge_choice_blocks_merging");
    EXPECT_GT(merging, 0.0);
    EXPECT_LT(merging, 9.0);
    EXPECT_GT(r.stats.numbers.at("merge_choice_cross_gain_first"), 1.0);
    EXPECT_GT(r.stats.numbers.at("merge_choice_cross_gain_second"), 1.0);
    std::printf("scene5, big sphere, 48x36 seed 2: %.0f of 9 blocks merge\n", merging);
    expectAgreesWithBdptOn(*scene, "scene5 big sphere", {"vcm:merge_choice=moments"}, 2);
}

// Where no pixel merges (passes 0-7, and every later pass when the choice
// finds no block) vcm's estimator is bdpt's with the same parts, and bdpt's
// code renders it: at 8 passes vcm's image is bdpt's bit for bit, with the
// light choices shared (scene8: four luminaires, its image-driven light
// paths; cloud_small: medium vertices). On scene1 no block merges: every
// pass after the measured ones is bdpt's too (sample 1's seed 2).
TEST(MergeChoice, UnmergedPassesAreBdptBitForBit) {
    for (const char* name : {"scene8.geom", "cloud_small.geom"}) {
        const auto scene = tbtest::loadScene(name);
        const RunWithStats vcm = renderWithStats(*scene, {}, 32, 24, 8, 0, 2);
        const RunWithStats bdpt = renderWithStats(*scene, {}, 32, 24, 8, 0, 2, "bdpt");
        ASSERT_EQ(vcm.image.size(), bdpt.image.size());
        EXPECT_EQ(0, std::memcmp(vcm.image.data(), bdpt.image.data(), vcm.image.size() * sizeof(float))) << name;
        EXPECT_EQ(vcm.stats.numbers.at("passes_by_bdpt"), 8.0) << name;
        EXPECT_EQ(vcm.stats.text.at("light_paths"), bdpt.stats.text.at("light_paths")) << name;
    }
    const auto scene1 = tbtest::loadScene("scene1.geom");
    const RunWithStats r = renderWithStats(*scene1, {}, 32, 24, 24, 0, 2);
    EXPECT_EQ(r.stats.numbers.at("merge_choice_blocks_merging"), 0.0);
    EXPECT_EQ(r.stats.numbers.at("passes_by_bdpt"), 16.0);  // passes 0-7 and 16-23
    EXPECT_EQ(r.stats.numbers.at("merge_choice_passes_measured"), 8.0);
}

// With the choice made (after pass 16), the same bits for any thread count:
// the decision comes from film statistics merged in tile order.
TEST(MergeChoice, BitIdenticalAcrossThreadCounts) {
    const auto scene = tbtest::loadScene(scene5BigSphere(), true);
    std::vector<float> first;
    for (int threads : {1, 2, 3}) {
        const RunWithStats r = renderWithStats(*scene, {"merge_choice=moments"}, 40, 30, 20, threads, 6);
        EXPECT_EQ(r.stats.numbers.at("merge_choice_passes_measured"), 8.0);
        EXPECT_EQ(r.stats.numbers.at("merge_choice_blocks_merging"), 1.0);  // at seed 6 one block of 6 merges
        if (first.empty()) first = r.image;
        else ASSERT_EQ(0, std::memcmp(first.data(), r.image.data(), first.size() * sizeof(float))) << threads << " threads";
    }
}

// A block that does not merge is mode=vc's image bit for bit: the same light
// and camera subpaths, every weight with eta = 0, the t = 1 splats landing in
// it included (they take the landing pixel's flag, not their light path's
// pixel's). scene5 at 32 x 16: the checker merges in block 0 (x < 16) only.
TEST(MergeChoice, BlocksThatDoNotMergeAreVcBitForBit) {
    const auto scene = tbtest::loadScene("scene5.geom");
    const RunWithStats vc = renderWithStats(*scene, {"mode=vc"}, 32, 16, 4, 0, 3);
    const RunWithStats mixed = renderWithStats(*scene, {"merge_choice=checker"}, 32, 16, 4, 0, 3);
    int differ = 0;
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 32; ++x) {
            const size_t i = size_t(y * 32 + x);
            if (x >= 16) ASSERT_EQ(vc.image[i], mixed.image[i]) << "pixel " << x << "," << y;
            else differ += vc.image[i] != mixed.image[i];
        }
    EXPECT_GT(differ, 128) << "the merging block should differ from vc";
    EXPECT_GT(mixed.stats.numbers.at("merges"), 0.0);
}

// vcm sums each merge's light vertices in the map's order, which the photon
// maps make the same for every index (photon_map.h): FLANN and the hashed
// grid give the same bits, so the index is a speed choice only.
TEST(Vcm, FlannAndGridGiveTheSameBits) {
    const auto scene = tbtest::loadScene("scene5.geom");
    RenderSpec rs;
    rs.integrator = "vcm";
    rs.spp = 4;
    rs.params = {"index=grid", "merge_choice=always"};  // merging in every pass
    const BlockImage a = tbtest::renderBlocks(*scene, rs);
    rs.params = {"index=flann", "merge_choice=always"};
    const BlockImage b = tbtest::renderBlocks(*scene, rs);
    EXPECT_EQ(a.mean, b.mean);
    EXPECT_GT(a.imageMean, 0.0);
}

// lt with a camera ray sees luminaires through mirrors (L S E, which no splat
// samples): with one level of reflection, a pixel whose probe rays all meet
// scene2's mirror floor (s 0.5) and then the emitting ceiling (Le 0.5) is
// exactly 0.5 * 0.5 = 0.25 in every sample; emission=light leaves it black.
TEST(LightTracerCameraRay, SeesTheCeilingInTheMirror) {
    const auto scene = tbtest::loadScene("scene2.geom");
    const int W = 48, H = 36;
    const tb::Camera camera(tb::CameraParams{}, W, H);
    std::vector<char> mask(size_t(W) * H, 1);
    int inMirror = 0;
    for (int i = 0; i < W * H; ++i) {
        for (int k = 0; k < 16 && mask[i]; ++k) {
            const tb::Ray r = camera.generateRay(float(i % W) + (float(k % 4) + 0.5f) / 4, float(i / W) + (float(k / 4) + 0.5f) / 4);
            const auto h = scene->intersect(r);
            if (!h || scene->material(h->prim).type != tb::MaterialType::Mirror) {
                mask[i] = 0;
                break;
            }
            const tb::Vec3 wi = tb::reflect(-r.d, h->ng);
            const auto h2 = scene->intersect(tb::spawnRay(h->p, h->ng, wi));
            mask[i] = h2 && tb::emittedRadiance(scene->material(h2->prim), h2->ng, -wi) > 0;
        }
        inMirror += mask[i];
    }
    ASSERT_GT(inMirror, 50);
    for (const char* mode : {"emission=camera", "emission=footprint", "emission=light"}) {
        RenderSpec rs;
        rs.integrator = "lt";
        rs.params = {mode};
        rs.maxBounces = 1;
        rs.spp = 4;
        rs.width = W, rs.height = H;
        const BlockImage b = tbtest::renderBlocks(*scene, rs);
        const float expected = std::string(mode) == "emission=light" ? 0.0f : 0.25f;
        for (int i = 0; i < W * H; ++i)
            if (mask[i]) {
                ASSERT_NEAR(b.image[i], expected, 1e-5f) << mode << " pixel " << i;
            }
    }
}

// No NaN, Inf or negative value on any seed scene (scene4's 0.1 m light at
// radiance 1800 and scene5's tangent glass sphere included), and light reaches the film.
class Stability : public testing::TestWithParam<std::string> {};

TEST_P(Stability, NoInvalidValuesOnAnySeedScene) {
    for (int i = 0; i <= 10; ++i) {
        const std::string name = "scene" + std::to_string(i) + ".geom";
        const auto scene = tbtest::loadScene(name);
        RenderSpec rs;
        setIntegrator(rs, GetParam());
        rs.width = 40, rs.height = 30, rs.spp = 4;
        const BlockImage b = tbtest::renderBlocks(*scene, rs);
        EXPECT_EQ(b.stats.counters.invalidSamples, 0u) << name;
        for (float v : b.image) ASSERT_TRUE(std::isfinite(v) && v >= 0) << name << " pixel value " << v;
        EXPECT_GT(b.imageMean, 0.0) << name << " rendered black";
    }
}

// Seen from outside, a closed room must be exactly black: any light there
// leaked through an edge or corner. Cameras look at a room corner from outside
// (scene3, scene5, scene7) and at the outer corner of the 10 x 10 grid (scene9,
// coordinates ~ 57 m), with the rays grazing along the walls.
TEST_P(Stability, NoLightLeaksOutOfClosedRooms) {
    struct View {
        std::string scene;
        tb::CameraParams cam;
    };
    const std::vector<View> views = {
        {"scene3.geom", {{4.5f, 1.5f, -4.5f}, {3.0f, 1.5f, -3.0f}, {0, 1, 0}, 40}},
        {"scene5.geom", {{3.2f, 3.3f, -3.2f}, {3.0f, 3.0f, -3.0f}, {0, 1, 0}, 60}},
        {"scene7.geom", {{3.3f, 0.2f, 0.0f}, {3.0f, 0.0f, -3.0f}, {0, 1, 0}, 90}},
        {"scene9.geom", {{-58.0f, 1.5f, 59.5f}, {-57.0f, 1.5f, 57.0f}, {0, 1, 0}, 50}},
    };
    for (const auto& v : views) {
        const auto scene = tbtest::loadScene(v.scene);
        const tb::Camera camera(v.cam, 40, 30);
        tb::RenderContext ctx{*scene, camera, 5, {}, 3};
        RenderSpec rs;
        setIntegrator(rs, GetParam());
        auto integrator = tb::makeIntegrator(rs.integrator, tb::ParamMap::fromStrings(rs.params));
        tb::RenderSettings settings;
        settings.spp = 16;
        const auto out = tb::render(ctx, *integrator, settings);
        const auto img = out.film.image(0, out.stats.spp);
        double maxv = 0;
        for (float x : img) maxv = std::max(maxv, double(x));
        EXPECT_EQ(maxv, 0.0) << v.scene << ": light leaked outside the room";
        // The view must actually see the room: a ray through the centre hits it.
        EXPECT_TRUE(scene->intersect(camera.generateRay(20, 15)).has_value()) << v.scene;
    }
}

INSTANTIATE_TEST_SUITE_P(Registry, Stability, testing::ValuesIn(tb::integratorNames()),
                         [](const auto& info) { return info.param; });
INSTANTIATE_TEST_SUITE_P(Emission, Stability, testing::ValuesIn(kEmissionVariants),
                         [](const auto& info) { return testName(info.param); });
INSTANTIATE_TEST_SUITE_P(Photon, Stability, testing::ValuesIn(kPhotonVariants),
                         [](const auto& info) { return testName(info.param); });
INSTANTIATE_TEST_SUITE_P(Merging, Stability, testing::ValuesIn(kMergingVariants),
                         [](const auto& info) { return testName(info.param); });

// Same seed, same bits, for any thread count (splats included).
class Determinism : public testing::TestWithParam<std::string> {};

TEST_P(Determinism, BitIdenticalAcrossThreadCounts) {
    const auto scene = tbtest::loadScene("scene5.geom");
    std::vector<float> first;
    for (int threads : {1, 2, 3}) {
        RenderSpec rs;
        setIntegrator(rs, GetParam());
        rs.width = 40, rs.height = 30, rs.spp = 6, rs.threads = threads;
        const BlockImage b = tbtest::renderBlocks(*scene, rs);
        if (first.empty()) first = b.image;
        else ASSERT_EQ(0, std::memcmp(first.data(), b.image.data(), first.size() * sizeof(float))) << threads << " threads";
    }
    RenderSpec other;
    setIntegrator(other, GetParam());
    other.width = 40, other.height = 30, other.spp = 6, other.seed = 8;
    const BlockImage b = tbtest::renderBlocks(*scene, other);
    EXPECT_NE(0, std::memcmp(first.data(), b.image.data(), first.size() * sizeof(float))) << "seed has no effect";
}

// Skipping the specular code on an all-diffuse scene changes speed, not the image.
TEST_P(Determinism, ForcedSpecularGivesTheSameImageOnDiffuseScenes) {
    const auto scene = tbtest::loadScene("scene3.geom");
    ASSERT_FALSE(scene->features().specular());
    RenderSpec rs;
    setIntegrator(rs, GetParam());
    rs.width = 40, rs.height = 30, rs.spp = 4;
    const BlockImage a = tbtest::renderBlocks(*scene, rs);
    rs.forced.specular = true;
    const BlockImage b = tbtest::renderBlocks(*scene, rs);
    EXPECT_EQ(0, std::memcmp(a.image.data(), b.image.data(), a.image.size() * sizeof(float)));
}

INSTANTIATE_TEST_SUITE_P(Registry, Determinism, testing::ValuesIn(tb::integratorNames()),
                         [](const auto& info) { return info.param; });
INSTANTIATE_TEST_SUITE_P(Emission, Determinism, testing::ValuesIn(kEmissionVariants),
                         [](const auto& info) { return testName(info.param); });
INSTANTIATE_TEST_SUITE_P(Photon, Determinism, testing::ValuesIn(kPhotonVariants),
                         [](const auto& info) { return testName(info.param); });
INSTANTIATE_TEST_SUITE_P(Merging, Determinism, testing::ValuesIn(kMergingVariants),
                         [](const auto& info) { return testName(info.param); });
// (Thread-count determinism of every integrator with every sampler: tests/sampler_test.cpp.)

TEST(Effects, IntegratorsReportWhatTheSceneCallsFor) {
    const auto diffuse = tbtest::loadScene("scene3.geom");
    const auto glass = tbtest::loadScene("scene5.geom");
    for (const auto& name : tb::integratorNames()) {
        const tb::Camera cam(tb::CameraParams{}, 8, 6);
        auto a = tb::makeIntegrator(name, {});
        a->prepare(tb::RenderContext{*diffuse, cam, 5, {}, 1});
        EXPECT_NE(a->effects().find("diffuse-only-paths"), std::string::npos) << name << ": " << a->effects();
        auto b = tb::makeIntegrator(name, {});
        b->prepare(tb::RenderContext{*glass, cam, 5, {}, 1});
        EXPECT_NE(b->effects().find("specular-paths"), std::string::npos) << name << ": " << b->effects();
    }
    EXPECT_EQ(glass->features().describe(), "luminaires=1 mirrors=no dielectrics=yes spheres=yes media=no");
}

// vcm and bpm name their light choices in the effects and the sidecar as
// bdpt and lt do, where a scene has a choice (scene8: four lights), and not
// on one light (scene5); bpm with nee=false has no light sampler (no strategy s = 1).
TEST(Effects, VcmAndBpmNameTheirLightChoices) {
    const auto four = tbtest::loadScene("scene8.geom");
    const auto one = tbtest::loadScene("scene5.geom");
    const tb::Camera cam(tb::CameraParams{}, 8, 6);
    auto vcm = tb::makeIntegrator("vcm", {});
    vcm->prepare(tb::RenderContext{*four, cam, 5, {}, 1});
    EXPECT_NE(vcm->effects().find("light-sampler(spatial) light-paths(image)"), std::string::npos) << vcm->effects();
    vcm->beginPass(tb::RenderContext{*four, cam, 5, {}, 1}, 0);
    tb::IntegratorStats st;
    vcm->reportStats(st);
    EXPECT_EQ(st.text["light_sampler"], "spatial");
    EXPECT_EQ(st.text["light_paths"], "image");
    EXPECT_GT(st.numbers["light_paths_estimate_paths"], 0.0);
    auto bpm = tb::makeIntegrator("bpm", {});
    bpm->prepare(tb::RenderContext{*four, cam, 5, {}, 1});
    EXPECT_NE(bpm->effects().find("merging+next-event"), std::string::npos) << bpm->effects();
    EXPECT_NE(bpm->effects().find("light-sampler(spatial) light-paths(image)"), std::string::npos) << bpm->effects();
    auto bpmMerges = tb::makeIntegrator("bpm", tb::ParamMap::fromStrings({"nee=false"}));
    bpmMerges->prepare(tb::RenderContext{*four, cam, 5, {}, 1});
    EXPECT_NE(bpmMerges->effects().find("light-paths(image)"), std::string::npos) << bpmMerges->effects();
    EXPECT_EQ(bpmMerges->effects().find("light-sampler"), std::string::npos) << bpmMerges->effects();
    auto old = tb::makeIntegrator("vcm", tb::ParamMap::fromStrings({"light_sampler=power", "light_paths=power"}));
    old->prepare(tb::RenderContext{*four, cam, 5, {}, 1});
    EXPECT_EQ(old->effects().find("light-"), std::string::npos) << old->effects();
    auto single = tb::makeIntegrator("vcm", {});
    single->prepare(tb::RenderContext{*one, cam, 5, {}, 1});
    EXPECT_EQ(single->effects().find("light-"), std::string::npos) << single->effects();
}

TEST(Params, UnknownKeyListsTheValidOnes) {
    try {
        tb::makeIntegrator("pt", tb::ParamMap::fromStrings({"bogus=1"}));
        FAIL() << "no error";
    } catch (const tb::ParamError& e) {
        EXPECT_NE(std::string(e.what()).find("valid: nee, rr, rr_depth"), std::string::npos) << e.what();
    }
    EXPECT_THROW(tb::makeIntegrator("nope", {}), tb::ParamError);
    EXPECT_THROW(tb::makeIntegrator("pt", tb::ParamMap::fromStrings({"nee=maybe"})), tb::ParamError);
    EXPECT_THROW(tb::makeIntegrator("bdpt", tb::ParamMap::fromStrings({"mis=cubic"})), tb::ParamError);
    EXPECT_THROW(tb::makeIntegrator("bdpt", tb::ParamMap::fromStrings({"emission=pbrt"})), tb::ParamError);
    EXPECT_THROW(tb::makeIntegrator("lt", tb::ParamMap::fromStrings({"emission="})), tb::ParamError);
    EXPECT_THROW(tb::ParamMap::fromStrings({"novalue"}), tb::ParamError);
}

}  // namespace

namespace {

// Embree (quads; double-precision user-geometry spheres) agrees with the
// brute-force double-precision reference on random rays: same primitive, same
// distance to 1e-4 relative (float vertex data). Rays start on the surfaces,
// as bounced paths do, and in free space. Seed: Rng(41, scene, ray).
TEST(Geometry, EmbreeMatchesBruteForce) {
    int compared = 0;
    for (const char* name : {"scene5.geom", "scene6.geom", "scene2.geom"}) {
        const auto scene = tbtest::loadScene(name);
        for (int k = 0; k < 20000; ++k) {
            tb::Rng rng(41, uint64_t(name[5]), uint64_t(k));
            tb::Ray ray;
            if (k % 2 == 0) {
                ray.o = {-2.9f + 5.8f * rng.uniform(), 0.05f + 2.9f * rng.uniform(), -2.9f + 5.8f * rng.uniform()};
                ray.d = tb::sampleUniformSphere({rng.uniform(), rng.uniform()});
            } else {
                const int prim = int(rng.uniform() * float(scene->primitiveCount()));
                tb::Vec3 p, n;
                tb::samplePrimitiveArea(scene->primitive(prim), {rng.uniform(), rng.uniform()}, &p, &n);
                tb::Vec3 d = tb::sampleUniformSphere({rng.uniform(), rng.uniform()});
                ray = tb::spawnRay(p, n, d);
            }
            const auto a = scene->intersect(ray);
            const auto b = scene->intersectBruteForce(ray);
            ASSERT_EQ(a.has_value(), b.has_value()) << name << " ray " << k;
            if (!a) continue;
            EXPECT_NEAR(a->t, b->t, 1e-4f * std::max(1.0f, b->t)) << name << " ray " << k;
            if (std::fabs(a->t - b->t) > 1e-5f * std::max(1.0f, b->t)) continue;
            // Different primitives only where two meet (edges, table legs on the floor).
            if (a->prim != b->prim) {
                EXPECT_LT(tb::length(a->p - b->p), 1e-3f) << name << " ray " << k;
            }
            ++compared;
        }
    }
    EXPECT_GT(compared, 50000);
}

// No self-intersection: a ray leaving a planar quad cannot meet the quad
// again, so its first hit is another primitive at a positive distance. Checked
// at every room of scene10 (coordinates to 57 m) and on the small furniture
// boxes there. Seed: Rng(43, 0, ray).
TEST(Geometry, SpawnedRaysNeverHitTheirOwnQuad) {
    const auto scene = tbtest::loadScene("scene10.geom");
    int selfHits = 0, escaped = 0;
    const int n = 200000;
    for (int k = 0; k < n; ++k) {
        tb::Rng rng(43, 0, uint64_t(k));
        const int prim = int(rng.uniform() * float(scene->primitiveCount()));
        tb::Vec3 p, ng;
        tb::samplePrimitiveArea(scene->primitive(prim), {rng.uniform(), rng.uniform()}, &p, &ng);
        const tb::Vec3 side = rng.uniform() < 0.5f ? ng : -ng;
        const tb::Vec3 local = tb::sampleCosineHemisphere({rng.uniform(), rng.uniform()});
        const tb::Ray ray = tb::spawnRay(p, ng, tb::Frame(side).toWorld(local));
        const auto hit = scene->intersect(ray);
        if (!hit) {
            ++escaped;  // outer faces of the outer walls look into black space
            continue;
        }
        selfHits += hit->prim == prim;
    }
    EXPECT_EQ(selfHits, 0);
    EXPECT_LT(escaped, n / 4);
}

}  // namespace
