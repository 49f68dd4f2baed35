// testbed_bench: Google Benchmark suite. Single-threaded throughout, so the
// numbers are per core and comparable within one run (the machines are shared:
// compare ratios from one run, not absolute values across runs).
//   Embree/<scene>        raw rtcIntersect1 on the incoherent rays PT traces (rays/s)
//   PT/<scene>            the path tracer, 64x48 at 64 spp per iteration (samples/s, rays/s)
//   BDPT/<scene>, LT/<scene>   64x48 at 1 spp; all at the default sampler
//   *_ForcedSpecular      the same with the specular code forced on: what
//                         the scene analysis saves on all-diffuse scenes
//   PhotonTrace/<scene>   photon tracing, photons emitted per second
//   FlannBuild/<n>, NanoflannBuild/<n>   k-d tree over n photons traced in scene7
//   FlannKnn/<k>, NanoflannKnn/<k>       k-nearest queries/s (max radius 0.3 m) on 1e6 photons,
//                                        at surface points; threads:2 = two threads querying
//   FlannRadius, NanoflannRadius         radius-0.05 m queries/s on 1e6 photons
//   GridBuild/<n>, GridRadius            the hashed grid (cells for a 0.05 m radius): build, radius queries
//   PM/<scene>, PPM/<scene>              one pass of 160x120 per iteration at the defaults
//   Sampler/PtPath_<kind>  the draws of one 5-bounce pt sample, no rays (samples/s)
//   Sampler/<PT|BDPT|LT>_<kind>/<scene>  renders as above with that sampler
//   LightSampler/Build_<scene>            light BVH construction (bytes, nodes)
//   LightSampler/Sample_<kind>_<scene>    one light choice at a shading point
//   LightSampler/Pmf_<kind>_<scene>       the pmf of a given light there (MIS)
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

#include <tbb/task_arena.h>

#include <array>
#include <cctype>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/scene/bsdf.h"
#include "core/scene/camera.h"
#include "core/lights/light_cache.h"
#include "core/lights/light_sampler.h"
#include "core/scene/medium.h"
#include "core/input/parser.h"
#include "core/photon_map/photon_map.h"
#include "integrators/photon/photon_tracer.h"
#include "core/render/render.h"
#include "core/sampling/sampler.h"
#include "core/sampling/sampling.h"
#include "core/scene/scene.h"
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

void Render(benchmark::State& state, const std::string& integrator, const std::string& name, bool forceSpecular,
            tb::SamplerKind sampler = tb::kDefaultSampler, int spp = 1) {
    const tb::Scene& s = scene(name);
    const tb::Camera camera(tb::CameraParams{}, 64, 48);
    tb::ForcedEffects forced;
    forced.specular = forceSpecular;
    const tb::RenderContext ctx{s, camera, 5, forced, 1};
    auto integ = tb::makeIntegrator(integrator, {});
    tb::RenderSettings settings;
    settings.spp = spp;
    settings.threads = 1;
    settings.sampler = sampler;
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

// The draws of one 5-bounce pt sample (film; per bounce light choice, light
// point, polar direction, roulette), Sampler construction included: the
// sampler's own cost per pixel sample, without the rays.
void SamplerPath(benchmark::State& state, tb::SamplerKind kind) {
    namespace d = tb::dims;
    uint64_t i = 0;
    float acc = 0;
    for (auto _ : state) {
        tb::Sampler sampler(kind, 1, i % 19200, i / 19200, 64);
        ++i;
        acc += sampler.get2D(d::kFilm).x;
        for (int b = 0; b < 5; ++b) {
            acc += sampler.get1D(d::camera(b, d::kLightChoice));
            acc += sampler.get2D(d::camera(b, d::kLightPoint)).y;
            acc += sampler.get2DPolar(d::camera(b, d::kDirection)).x;
            acc += sampler.get1D(d::camera(b, d::kRoulette));
        }
    }
    benchmark::DoNotOptimize(acc);
    state.counters["samples_per_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

// Photon tracing on one thread: photons emitted per second, stored per second.
tb::PhotonTraceResult tracePhotonsOn(const tb::Scene& s, int64_t n, uint64_t stream, int threads) {
    const tb::Camera camera(tb::CameraParams{}, 64, 48);
    const tb::RenderContext ctx{s, camera, 5, {}, 1};
    tb::PhotonTraceSettings ts;
    ts.count = n;
    ts.stream = stream;
    ts.maxStoredBounces = 4;
    ts.specular = s.features().specular();
    tbb::task_arena arena(threads);
    tb::PhotonTraceResult r;
    arena.execute([&] { r = tb::tracePhotons(ctx, ts); });
    return r;
}

void PhotonTrace(benchmark::State& state, const std::string& name) {
    const tb::Scene& s = scene(name);
    uint64_t emitted = 0, stored = 0, pass = 0;
    for (auto _ : state) {
        const auto r = tracePhotonsOn(s, 100000, tb::kPhotonStreamBase + pass++, 1);
        emitted += uint64_t(r.emitted), stored += r.photons.size();
    }
    using C = benchmark::Counter;
    state.counters["photons_per_s"] = C(double(emitted), C::kIsRate);
    state.counters["stored_per_s"] = C(double(stored), C::kIsRate);
}

// 1e6 photons stored in scene7 (the furnished room), and query points on its surfaces
// (photon positions from an independent trace, with their normals). Built once, in a
// thread-safe static initialiser: the two-thread query benchmarks call this concurrently.
const std::vector<tb::Photon>& benchPhotons(bool queries) {
    static const std::array<std::vector<tb::Photon>, 2> data = [] {
        std::array<std::vector<tb::Photon>, 2> d;
        for (int q = 0; q < 2; ++q) {
            auto r = tracePhotonsOn(scene("scene7.geom"), 600000, tb::kPhotonStreamBase + (q ? 999 : 0), 2);
            d[q] = std::move(r.photons);
            d[q].resize(std::min<size_t>(d[q].size(), q ? 1 << 16 : 1000000));
        }
        return d;
    }();
    return data[queries ? 1 : 0];
}

void PhotonMapBuild(benchmark::State& state, tb::PhotonIndexKind kind) {
    const auto& all = benchPhotons(false);
    const std::vector<tb::Photon> ph(all.begin(), all.begin() + std::min<size_t>(all.size(), size_t(state.range(0))));
    double bytes = 0;
    for (auto _ : state) {
        tb::PhotonMap map(kind);
        map.build(ph, 0.05f);  // the grid's cell is set by the radius; the trees ignore it
        bytes = double(map.bytes()) / double(map.size());
        benchmark::DoNotOptimize(map);
    }
    state.counters["photons"] = double(ph.size());
    state.counters["bytes_per_photon"] = bytes;
    state.counters["photons_per_s"] = benchmark::Counter(double(state.iterations()) * double(ph.size()), benchmark::Counter::kIsRate);
}

const tb::PhotonMap& benchMap(tb::PhotonIndexKind kind) {
    static const std::array<std::unique_ptr<tb::PhotonMap>, 3> maps = [] {
        std::array<std::unique_ptr<tb::PhotonMap>, 3> m;
        for (auto k : {tb::PhotonIndexKind::Flann, tb::PhotonIndexKind::Nanoflann, tb::PhotonIndexKind::Grid}) {
            m[int(k)] = std::make_unique<tb::PhotonMap>(k);
            m[int(k)]->build(benchPhotons(false), 0.05f);
        }
        return m;
    }();
    return *maps[int(kind)];
}

void PhotonMapQuery(benchmark::State& state, tb::PhotonIndexKind kind, bool knn) {
    const tb::PhotonMap& map = benchMap(kind);
    const auto& q = benchPhotons(true);
    std::vector<tb::PhotonNeighbor> nb;
    size_t i = size_t(state.thread_index()) * 7919, found = 0;
    const int k = int(state.range(0));
    for (auto _ : state) {
        const tb::Vec3 x = q[i++ % q.size()].p;
        if (knn) map.knn(x, k, 0.09f, nb);
        else map.withinRadius(x, 0.05f * 0.05f, nb);
        found += nb.size();
    }
    using C = benchmark::Counter;
    state.counters["queries_per_s"] = C(double(state.iterations()), C::kIsRate);
    state.counters["mean_found"] = C(double(found) / double(std::max<int64_t>(1, state.iterations())), C::kAvgThreads);
}

void PhotonRender(benchmark::State& state, const std::string& integrator, const std::string& name) {
    const tb::Scene& s = scene(name);
    const tb::Camera camera(tb::CameraParams{}, 160, 120);
    const tb::RenderContext ctx{s, camera, 5, {}, 1};
    tb::RenderSettings settings;
    settings.spp = 1;
    settings.threads = 1;
    uint64_t samples = 0, pass = 0;
    for (auto _ : state) {
        // A new integrator per iteration: its first pass, photon tracing and tree build included.
        tb::RenderContext c = ctx;
        c.seed = 1 + pass++;
        auto integ = tb::makeIntegrator(integrator, {});
        const auto out = tb::render(c, *integ, settings);
        samples += uint64_t(out.stats.samples());
    }
    state.counters["samples_per_s"] = benchmark::Counter(double(samples), benchmark::Counter::kIsRate);
}

// Shading points: first hits of camera rays of the default view, and points on
// random primitives (other rooms too), 4096 of them, cycled through.
std::vector<std::pair<tb::Vec3, tb::Vec3>> shadingPoints(const tb::Scene& s) {
    std::vector<std::pair<tb::Vec3, tb::Vec3>> pts;
    const tb::Camera camera(tb::CameraParams{}, 64, 48);
    for (uint64_t k = 0; pts.size() < 4096; ++k) {
        tb::Rng rng(6, k, 0);
        if (k % 2 == 0) {
            if (const auto hit = s.intersect(camera.generateRay(rng.uniform() * 64, rng.uniform() * 48)))
                pts.push_back({hit->p, hit->ng});
        } else {
            const int prim = std::min(int(rng.uniform() * float(s.primitiveCount())), s.primitiveCount() - 1);
            tb::Vec3 p, n;
            tb::samplePrimitiveArea(s.primitive(prim), {rng.uniform(), rng.uniform()}, &p, &n);
            pts.push_back({p, n});
        }
    }
    return pts;
}

void LightSamplerBuild(benchmark::State& state, const std::string& name) {
    const tb::Scene& s = scene(name);
    uint64_t bytes = 0;
    int nodes = 0;
    for (auto _ : state) {
        const tb::LightSampler tree(s, tb::LightSamplerKind::Tree);
        bytes = tree.memoryBytes(), nodes = tree.nodeCount();
        benchmark::DoNotOptimize(bytes);
    }
    state.counters["bytes"] = double(bytes);
    state.counters["nodes"] = nodes;
    state.counters["lights"] = s.lightCount();
}

void LightSamplerQuery(benchmark::State& state, const std::string& name, tb::LightSamplerKind kind, bool pmf) {
    const tb::Scene& s = scene(name);
    const tb::LightSampler sampler(s, kind);
    const auto pts = shadingPoints(s);
    tb::Rng rng(7, 0, 0);
    size_t i = 0;
    float acc = 0;
    for (const auto& [p, n] : pts) acc += sampler.pmf(p, n, 0);  // spatial: build the cells first (timed below)
    for (auto _ : state) {
        const auto& [p, n] = pts[i++ & 4095];
        if (pmf) acc += sampler.pmf(p, n, int(i % uint64_t(s.lightCount())));
        else acc += sampler.sample(p, n, rng.uniform()).pmf;
    }
    benchmark::DoNotOptimize(acc);
    state.counters["queries_per_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

// The spatial cache's lazy cells: a fresh cache per iteration, then one query
// at each of the 4096 shading points, so that the time is that of building
// every cell they fall in (counter `cells`) plus 4096 alias lookups.
void LightCacheCells(benchmark::State& state, const std::string& name) {
    const tb::Scene& s = scene(name);
    const auto pts = shadingPoints(s);
    int cells = 0;
    uint64_t bytes = 0;
    for (auto _ : state) {
        const tb::SpatialLightCache cache(s);
        float acc = 0;
        for (const auto& pn : pts) acc += cache.pmf(pn.first, 0);
        benchmark::DoNotOptimize(acc);
        cells = cache.cellsBuilt(), bytes = cache.memoryBytes();
    }
    state.counters["cells"] = cells;
    state.counters["bytes"] = double(bytes);
    state.counters["cells_per_s"] = benchmark::Counter(double(cells) * double(state.iterations()), benchmark::Counter::kIsRate);
}

// Participating media.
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
        tb::PhotonTraceSettings vs;  // as vpm's volume batch
        vs.count = 100000;
        vs.media = true;
        vs.surface = tb::SurfaceStore::None;
        vs.storeVolume = true;
        return tb::tracePhotons(ctx, vs).volume;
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
        // 64 spp a frame, so that set-up done once per render (the spatial light
        // cache's cells: about 20 ms on scene10) weighs as in a render of seconds.
        benchmark::RegisterBenchmark(("PT/" + id).c_str(),
                                     [s](benchmark::State& st) { Render(st, "pt", s, false, tb::kDefaultSampler, 64); })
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
    // Photon mapping.
    for (const char* sc : {"scene4.geom", "scene7.geom"}) {
        const std::string s = sc, id = s.substr(0, s.find('.'));
        benchmark::RegisterBenchmark(("PhotonTrace/" + id).c_str(), [s](benchmark::State& st) { PhotonTrace(st, s); })
            ->Unit(benchmark::kMillisecond);
    }
    for (auto [kind, nm] : {std::pair{tb::PhotonIndexKind::Flann, "Flann"}, std::pair{tb::PhotonIndexKind::Nanoflann, "Nanoflann"}}) {
        const std::string n = nm;
        const tb::PhotonIndexKind kd = kind;
        benchmark::RegisterBenchmark((n + "Build").c_str(), [kd](benchmark::State& st) { PhotonMapBuild(st, kd); })
            ->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond);
        benchmark::RegisterBenchmark((n + "Knn").c_str(), [kd](benchmark::State& st) { PhotonMapQuery(st, kd, true); })
            ->Arg(50)->Arg(100)->Threads(1)->Threads(2)->UseRealTime();
        benchmark::RegisterBenchmark((n + "Radius").c_str(), [kd](benchmark::State& st) { PhotonMapQuery(st, kd, false); })
            ->Arg(0)->Threads(1)->Threads(2)->UseRealTime();
    }
    benchmark::RegisterBenchmark("GridBuild", [](benchmark::State& st) { PhotonMapBuild(st, tb::PhotonIndexKind::Grid); })
        ->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark("GridRadius", [](benchmark::State& st) { PhotonMapQuery(st, tb::PhotonIndexKind::Grid, false); })
        ->Arg(0)->Threads(1)->Threads(2)->UseRealTime();
    for (const char* sc : {"scene4.geom", "scene7.geom"}) {
        const std::string s = sc, id = s.substr(0, s.find('.'));
        benchmark::RegisterBenchmark(("PM/" + id).c_str(), [s](benchmark::State& st) { PhotonRender(st, "pm", s); })
            ->Unit(benchmark::kMillisecond);
        benchmark::RegisterBenchmark(("PPM/" + id).c_str(), [s](benchmark::State& st) { PhotonRender(st, "ppm", s); })
            ->Unit(benchmark::kMillisecond);
    }
    // Samplers: the draws alone, and renders with each sampler.
    for (auto kind : {tb::SamplerKind::Independent, tb::SamplerKind::Stratified, tb::SamplerKind::Sobol})
        benchmark::RegisterBenchmark(("Sampler/PtPath_" + std::string(tb::samplerName(kind))).c_str(),
                                     [kind](benchmark::State& st) { SamplerPath(st, kind); });
    for (const char* sc : {"scene3.geom", "scene4.geom", "scene7.geom"})
        for (const char* integ : {"pt", "bdpt", "lt"})
            for (auto kind : {tb::SamplerKind::Independent, tb::SamplerKind::Sobol}) {
                const std::string s = sc, id = s.substr(0, s.find('.')), in = integ;
                std::string up = in;
                for (auto& ch : up) ch = char(std::toupper(ch));
                benchmark::RegisterBenchmark(("Sampler/" + up + "_" + tb::samplerName(kind) + "/" + id).c_str(),
                                             [s, in, kind](benchmark::State& st) { Render(st, in, s, false, kind); })
                    ->Unit(benchmark::kMillisecond);
            }
    // Light selection.
    for (const char* sc : {"scene8.geom", "scene10.geom"}) {
        const std::string s = sc, id = s.substr(0, s.find('.'));
        benchmark::RegisterBenchmark(("LightSampler/Build_" + id).c_str(), [s](benchmark::State& st) { LightSamplerBuild(st, s); })
            ->Unit(benchmark::kMicrosecond);
        benchmark::RegisterBenchmark(("LightSampler/SpatialCells_" + id).c_str(), [s](benchmark::State& st) { LightCacheCells(st, s); })
            ->Unit(benchmark::kMillisecond);
        for (auto kind : {tb::LightSamplerKind::Power, tb::LightSamplerKind::Uniform, tb::LightSamplerKind::Tree,
                          tb::LightSamplerKind::Spatial})
            for (bool pmf : {false, true})
                benchmark::RegisterBenchmark(
                    ("LightSampler/" + std::string(pmf ? "Pmf_" : "Sample_") + tb::lightSamplerName(kind) + "_" + id).c_str(),
                    [s, kind, pmf](benchmark::State& st) { LightSamplerQuery(st, s, kind, pmf); });
    }
    return 0;
}();

}  // namespace

BENCHMARK_MAIN();
