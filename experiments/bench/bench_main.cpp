// testbed_bench: Google Benchmark suite. Single-threaded throughout, so the
// numbers are per core and comparable within one run (the machines are shared:
// compare ratios from one run, not absolute values across runs).
//   Embree/<scene>        raw rtcIntersect1 on incoherent rays      (rays/s)
//   PT/<scene>            the path tracer, 64x48 image per iteration (samples/s, rays/s)
//   BDPT/<scene>, LT/<scene>
//   *_ForcedSpecular      the same with the specular code forced on: what
//                         the scene analysis saves on all-diffuse scenes
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>

#include <cctype>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/parser.h"
#include "core/render.h"
#include "core/sampling.h"
#include "core/scene.h"
#include "integrators/registry.h"

namespace {

const tb::Scene& scene(const std::string& name) {
    static std::map<std::string, std::unique_ptr<tb::Scene>> cache;
    auto& s = cache[name];
    if (!s) s = std::make_unique<tb::Scene>(tb::parseSceneFile(tb::resolveScenePath(name)));
    return *s;
}

// Incoherent rays: origins uniform in the scene's bounds (shrunk 2%), directions
// uniform on the sphere, as bounced paths in a closed room produce them.
std::vector<tb::Ray> incoherentRays(const tb::Scene& s, int n) {
    std::vector<tb::Ray> rays(n);
    const tb::Vec3 lo = s.boundsMin(), hi = s.boundsMax();
    const tb::Vec3 c = (lo + hi) * 0.5f, h = (hi - lo) * 0.49f;
    for (int i = 0; i < n; ++i) {
        tb::Rng rng(5, 0, uint64_t(i));
        const tb::Vec3 o{c.x + h.x * (2 * rng.uniform() - 1), c.y + h.y * (2 * rng.uniform() - 1),
                         c.z + h.z * (2 * rng.uniform() - 1)};
        rays[i] = {o, tb::sampleUniformSphere({rng.uniform(), rng.uniform()}), INFINITY};
    }
    return rays;
}

void Embree(benchmark::State& state, const std::string& name) {
    const tb::Scene& s = scene(name);
    const auto rays = incoherentRays(s, 1 << 18);
    auto* rtc = static_cast<RTCScene>(s.embreeHandle());
    size_t i = 0, hits = 0;
    for (auto _ : state) {
        const tb::Ray& r = rays[i++ & (rays.size() - 1)];
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        RTCRayHit rh;
        rh.ray.org_x = r.o.x, rh.ray.org_y = r.o.y, rh.ray.org_z = r.o.z;
        rh.ray.dir_x = r.d.x, rh.ray.dir_y = r.d.y, rh.ray.dir_z = r.d.z;
        rh.ray.tnear = 0, rh.ray.tfar = INFINITY, rh.ray.mask = ~0u, rh.ray.flags = 0, rh.ray.time = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(rtc, &ctx, &rh);
        hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    }
    benchmark::DoNotOptimize(hits);
    state.counters["rays_per_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

void Render(benchmark::State& state, const std::string& integrator, const std::string& name, bool forceSpecular) {
    const tb::Scene& s = scene(name);
    const tb::Camera camera(tb::CameraParams{}, 64, 48);
    tb::ForcedEffects forced;
    forced.specular = forceSpecular;
    const tb::RenderContext ctx{s, camera, 5, forced, 1};
    auto integ = tb::makeIntegrator(integrator, {});
    tb::RenderSettings settings;
    settings.spp = 1;
    settings.threads = 1;
    uint64_t rays = 0, shadow = 0, samples = 0;
    for (auto _ : state) {
        const auto out = tb::render(ctx, *integ, settings);
        rays += out.stats.counters.rays;
        shadow += out.stats.counters.shadowRays;
        samples += uint64_t(out.stats.samples());
    }
    using C = benchmark::Counter;
    state.counters["samples_per_s"] = C(double(samples), C::kIsRate);
    state.counters["rays_per_s"] = C(double(rays + shadow), C::kIsRate);
    state.counters["closest_per_s"] = C(double(rays), C::kIsRate);
    state.counters["shadow_per_s"] = C(double(shadow), C::kIsRate);
}

const int registered = [] {
    for (const char* sc : {"scene3.geom", "scene7.geom", "scene10.geom"}) {
        const std::string s = sc, id = s.substr(0, s.find('.'));
        benchmark::RegisterBenchmark(("Embree/" + id).c_str(), [s](benchmark::State& st) { Embree(st, s); })->MinTime(0.5);
        benchmark::RegisterBenchmark(("PT/" + id).c_str(), [s](benchmark::State& st) { Render(st, "pt", s, false); })
            ->Unit(benchmark::kMillisecond)->MinTime(0.5);
    }
    for (const char* sc : {"scene4.geom", "scene7.geom"}) {
        const std::string s = sc, id = s.substr(0, s.find('.'));
        for (const char* integ : {"bdpt", "lt"}) {
            const std::string in = integ;
            std::string up = in;
            for (auto& ch : up) ch = char(std::toupper(ch));
            benchmark::RegisterBenchmark((up + "/" + id).c_str(), [s, in](benchmark::State& st) { Render(st, in, s, false); })
                ->Unit(benchmark::kMillisecond)->MinTime(0.5);
        }
    }
    // What the scene analysis saves: the same all-diffuse scene with the specular code forced on.
    for (const char* integ : {"pt", "bdpt"}) {
        const std::string in = integ;
        std::string up = in;
        for (auto& ch : up) ch = char(std::toupper(ch));
        benchmark::RegisterBenchmark((up + "/scene3_ForcedSpecular").c_str(),
                                     [in](benchmark::State& st) { Render(st, in, "scene3.geom", true); })
            ->Unit(benchmark::kMillisecond)->MinTime(0.5);
        if (in == "bdpt")
            benchmark::RegisterBenchmark("BDPT/scene3", [](benchmark::State& st) { Render(st, "bdpt", "scene3.geom", false); })
                ->Unit(benchmark::kMillisecond)->MinTime(0.5);
    }
    return 0;
}();

}  // namespace

BENCHMARK_MAIN();
