// Samplers (core/sampler.h): the independent sampler reproduces the images of
// the code before samplers bit for bit; stratification of the 2-D projections
// before and after scrambling; scrambles that differ between pixels and seeds;
// determinism for any thread count; convergence on a pixel integral with a
// known answer (sobol's error falls faster than independent's).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <set>

#include "core/camera.h"
#include "core/sampler.h"
#include "test_util.h"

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
struct Golden {
    const char* scene;
    const char* integrator;
    std::vector<std::string> params;
    uint64_t hash;
};
const std::vector<Golden> kGolden = {
    {"scene3.geom", "pt", {}, 0x743e72c2e05afb90ull},
    {"scene3.geom", "pt", {"rr=true", "rr_depth=1"}, 0x7f5965f90b133755ull},
    {"scene3.geom", "bdpt", {}, 0x4c2b65d02c0026ccull},
    {"scene3.geom", "lt", {}, 0x7f83ddf273747480ull},
    {"scene3.geom", "pm", {"photons=2000", "caustic_photons=2000"}, 0xb2c6a66a48e693b9ull},
    {"scene3.geom", "ppm", {"photons_per_pass=2000"}, 0xf89d99759713c5abull},
    {"scene5.geom", "pt", {}, 0x68a47aa07970ab4bull},
    {"scene5.geom", "bdpt", {}, 0xad7598ac28c6681eull},
    {"scene5.geom", "lt", {}, 0x0a0ebb2a52a45449ull},
    {"scene5.geom", "pm", {"photons=2000", "caustic_photons=2000"}, 0x7c572073044f77f6ull},
    {"scene5.geom", "ppm", {"photons_per_pass=2000"}, 0xa9a8d3eca254f8aeull},
    {"cloud_small.geom", "pt", {"rr=true"}, 0x7821acf4a5abc9c9ull},
    {"cloud_small.geom", "pt", {"majorant=global"}, 0x0c7da161a4a7cab1ull},
    {"scene5.geom", "bdpt", {"emission=veach"}, 0xfb800f0aa09a38efull},
    {"scene5.geom", "lt", {"emission=camera"}, 0x6c2bba26ba349e4cull},
    {"scene8.geom", "lt", {"light_paths=power"}, 0x18f651b9cc06deeaull},
    {"scene8.geom", "bdpt", {"light_paths=power"}, 0x4bd04d31e788da38ull},
    {"scene8.geom", "pt", {"light_sampler=power"}, 0x40be6c9f01b4cae4ull},
    {"cloud_small.geom", "vpm", {"photons=2000", "volume_photons=2000"}, 0x6a82f8169bf83401ull},
};

TEST(IndependentSampler, ReproducesThePreSamplerImagesBitForBit) {
    std::set<std::string> covered;
    for (const Golden& g : kGolden) {
        const auto scene = tbtest::loadScene(g.scene);
        const auto out = renderSmall(*scene, g.integrator, g.params, SamplerKind::Independent, 2);
        std::string what = std::string(g.scene) + " " + g.integrator;
        for (const auto& p : g.params) what += " " + p;
        EXPECT_EQ(filmHash(out.film), g.hash) << what;
        covered.insert(g.integrator);
    }
    for (const std::string& name : tb::integratorNames()) EXPECT_TRUE(covered.count(name)) << name << " has no golden image";
}

}  // namespace
