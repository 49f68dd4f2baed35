// testbed_bench: Google Benchmark suite. Single-threaded throughout, so the
// numbers are per core and comparable within one run (the machines are shared:
// compare ratios from one run, not absolute values across runs).
//   Embree/<scene>        raw rtcIntersect1 on the incoherent rays PT traces (rays/s)
//   PT/<scene>            the path tracer, 64x48 image per iteration (samples/s, rays/s)
//   BDPT/<scene>, LT/<scene>
//   *_ForcedSpecular      the same with the specular code forced on: what
//                         the scene analysis saves on all-diffuse scenes
//   PT/cloud*, VPM/cloud* pt and vpm on the cloud scenes, one pass of 64x48 per
//                         iteration (vpm: including its photon tracing and map builds)
//   PT/scene3_ForcedMedia pt with its media path forced on (no medium): what
//                         media support costs a scene without media
//   Medium/Transmittance_{Grid,Global}/<scene>  ratio-tracking queries/s, shadow
//                         segments from points in the cloud's box to the fixture
//   VPM/VolumeMapBuild, VPM/VolumeMapKnn  volume photon map build (photons/s)
//                         and k = 50 queries (queries/s) on cloud.geom's map
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>

#include <cctype>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/bsdf.h"
#include "core/camera.h"
#include "core/medium.h"
#include "core/volume_photon_tracer.h"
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

// The closest-hit rays the path tracer itself traces (camera rays and
// cosine-sampled bounces, up to 6 per path, in path order), so that the raw
// Embree figure and PT's figure time the same kind of query.
std::vector<tb::Ray> pathTracerRays(const tb::Scene& s, size_t n) {
    std::vector<tb::Ray> rays;
    rays.reserve(n);
    const tb::Camera camera(tb::CameraParams{}, 64, 48);
    for (uint64_t k = 0; rays.size() < n; ++k) {
        tb::Rng rng(5, k % (64 * 48), k / (64 * 48));
        tb::Ray ray = camera.generateRay(float(k % 64) + rng.uniform(), float((k / 64) % 48) + rng.uniform());
        for (int depth = 0; depth < 6 && rays.size() < n; ++depth) {
            rays.push_back(ray);
            const auto hit = s.intersect(ray);
            if (!hit) break;
            const auto bs = tb::bsdfSample(s.material(hit->prim), hit->ng, -ray.d, rng.uniform(),
                                           {rng.uniform(), rng.uniform()}, tb::TransportMode::Radiance);
            if (!bs) break;
            ray = tb::spawnRay(hit->p, hit->ng, bs->wi);
        }
    }
    return rays;
}

void Embree(benchmark::State& state, const std::string& name) {
    const tb::Scene& s = scene(name);
    const auto rays = pathTracerRays(s, 1 << 18);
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

// Participating media (issue 7).
void MediumRender(benchmark::State& state, const std::string& integrator, const std::string& name,
                  const std::vector<std::string>& params, bool forceMedia) {
    const tb::Scene& s = scene(name);
    const tb::Camera camera(tb::CameraParams{}, 64, 48);
    tb::ForcedEffects forced;
    forced.media = forceMedia;
    const tb::RenderContext ctx{s, camera, 5, forced, 1};
    auto integ = tb::makeIntegrator(integrator, tb::ParamMap::fromStrings(params));
    tb::RenderSettings settings;
    settings.spp = 1;
    settings.threads = 1;
    uint64_t samples = 0;
    for (auto _ : state) samples += uint64_t(tb::render(ctx, *integ, settings).stats.samples());
    state.counters["samples_per_s"] = benchmark::Counter(double(samples), benchmark::Counter::kIsRate);
}

// Shadow segments as next-event estimation from inside the cloud traces them:
// uniform points in the medium's box to uniform points on the fixture.
std::vector<std::pair<tb::Vec3, tb::Vec3>> cloudSegments(const tb::Scene& s, size_t n) {
    std::vector<std::pair<tb::Vec3, tb::Vec3>> seg;
    const tb::Medium& m = s.media().at(0);
    for (size_t i = 0; i < n; ++i) {
        tb::Rng rng(11, 0, i);
        const tb::Vec3 e = m.hi() - m.lo();
        const tb::Vec3 p = m.lo() + tb::Vec3{e.x * rng.uniform(), e.y * rng.uniform(), e.z * rng.uniform()};
        const tb::LightPoint lp = s.sampleLightPoint(rng.uniform(), {rng.uniform(), rng.uniform()});
        seg.push_back({p, lp.p});
    }
    return seg;
}

void Transmittance(benchmark::State& state, const std::string& name, tb::MajorantMode mode) {
    const tb::Scene& s = scene(name);
    const auto seg = cloudSegments(s, 1 << 14);
    size_t i = 0;
    double sum = 0;
    for (auto _ : state) {
        const auto& [a, b] = seg[i & (seg.size() - 1)];
        tb::Rng rng(3, 1, i++);
        sum += tb::transmittanceRatio(s.media(), a, b - a, 1.0f, rng, mode);
    }
    benchmark::DoNotOptimize(sum);
    state.counters["queries_per_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
    state.counters["mean_T"] = sum / double(state.iterations());
}

// cloud.geom's volume map: 100000 emitted photons (one vpm pass's worth x 2).
const std::vector<tb::Photon>& cloudVolumePhotons() {
    static const std::vector<tb::Photon> photons = [] {
        const tb::Scene& s = scene("cloud.geom");
        const tb::Camera camera(tb::CameraParams{}, 64, 48);
        const tb::RenderContext ctx{s, camera, 5, {}, 1};
        tb::VolumePhotonTraceSettings vs;
        vs.count = 100000;
        vs.storeSurface = false;
        return tb::traceVolumePhotons(ctx, vs).volume;
    }();
    return photons;
}

void VolumeMapBuild(benchmark::State& state) {
    const auto& photons = cloudVolumePhotons();
    for (auto _ : state) {
        tb::PhotonMap map;
        map.build(photons);
        benchmark::DoNotOptimize(map.size());
    }
    state.counters["photons"] = double(photons.size());
    state.counters["photons_per_s"] =
        benchmark::Counter(double(photons.size()) * double(state.iterations()), benchmark::Counter::kIsRate);
}

void VolumeMapKnn(benchmark::State& state) {
    const auto& photons = cloudVolumePhotons();
    tb::PhotonMap map;
    map.build(photons);
    std::vector<tb::PhotonNeighbor> nb;
    size_t i = 0, found = 0;
    for (auto _ : state) {
        const tb::Photon& p = photons[(i++ * 7919) % photons.size()];  // queries where the photons are
        map.knn(p.p + tb::Vec3{0.01f, -0.02f, 0.015f}, 50, 0.3f * 0.3f, nb);
        found += nb.size();
    }
    benchmark::DoNotOptimize(found);
    state.counters["queries_per_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

const int registeredMedia = [] {
    for (const char* sc : {"cloud.geom", "cloud64.geom"}) {
        const std::string s = sc, id = s.substr(0, s.find('.'));
        benchmark::RegisterBenchmark(("PT/" + id).c_str(), [s](benchmark::State& st) { MediumRender(st, "pt", s, {}, false); })
            ->Unit(benchmark::kMillisecond);
        benchmark::RegisterBenchmark(("VPM/" + id).c_str(), [s](benchmark::State& st) { MediumRender(st, "vpm", s, {}, false); })
            ->Unit(benchmark::kMillisecond);
        benchmark::RegisterBenchmark(("Medium/Transmittance_Grid/" + id).c_str(),
                                     [s](benchmark::State& st) { Transmittance(st, s, tb::MajorantMode::Grid); });
        benchmark::RegisterBenchmark(("Medium/Transmittance_Global/" + id).c_str(),
                                     [s](benchmark::State& st) { Transmittance(st, s, tb::MajorantMode::Global); });
    }
    benchmark::RegisterBenchmark("PT/scene3_ForcedMedia", [](benchmark::State& st) { MediumRender(st, "pt", "scene3.geom", {}, true); })
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark("PT/scene3_MediaBaseline", [](benchmark::State& st) { MediumRender(st, "pt", "scene3.geom", {}, false); })
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark("VPM/VolumeMapBuild", VolumeMapBuild)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark("VPM/VolumeMapKnn", VolumeMapKnn);
    return 0;
}();

const int registered = [] {
    for (const char* sc : {"scene3.geom", "scene7.geom", "scene10.geom"}) {
        const std::string s = sc, id = s.substr(0, s.find('.'));
        benchmark::RegisterBenchmark(("Embree/" + id).c_str(), [s](benchmark::State& st) { Embree(st, s); });
        benchmark::RegisterBenchmark(("PT/" + id).c_str(), [s](benchmark::State& st) { Render(st, "pt", s, false); })
            ->Unit(benchmark::kMillisecond);
    }
    for (const char* sc : {"scene4.geom", "scene7.geom"}) {
        const std::string s = sc, id = s.substr(0, s.find('.'));
        for (const char* integ : {"bdpt", "lt"}) {
            const std::string in = integ;
            std::string up = in;
            for (auto& ch : up) ch = char(std::toupper(ch));
            benchmark::RegisterBenchmark((up + "/" + id).c_str(), [s, in](benchmark::State& st) { Render(st, in, s, false); })
                ->Unit(benchmark::kMillisecond);
        }
    }
    // What the scene analysis saves: the same all-diffuse scene with the specular code forced on.
    for (const char* integ : {"pt", "bdpt"}) {
        const std::string in = integ;
        std::string up = in;
        for (auto& ch : up) ch = char(std::toupper(ch));
        benchmark::RegisterBenchmark((up + "/scene3_ForcedSpecular").c_str(),
                                     [in](benchmark::State& st) { Render(st, in, "scene3.geom", true); })
            ->Unit(benchmark::kMillisecond);
        if (in == "bdpt")
            benchmark::RegisterBenchmark("BDPT/scene3", [](benchmark::State& st) { Render(st, "bdpt", "scene3.geom", false); })
                ->Unit(benchmark::kMillisecond);
    }
    return 0;
}();

}  // namespace

BENCHMARK_MAIN();
