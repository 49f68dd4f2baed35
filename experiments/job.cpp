#include "experiments/job.h"

#include <nlohmann/json.hpp>
#include <tbb/info.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <unistd.h>

#include "core/input/image_io.h"
#include "core/input/memory_budget.h"
#include "core/input/parser.h"
#include "core/scene/scene.h"
#include "integrators/registry.h"
#include "experiments/limits.h"
#include "experiments/pixel_classes.h"

namespace tb {

std::string hostName() {
    char buf[256] = {};
    return gethostname(buf, sizeof buf - 1) == 0 ? std::string(buf) : "unknown";
}

// Read once: every sidecar names it.
std::string cpuModel() {
    static const std::string model = [] {
        std::ifstream in("/proc/cpuinfo");
        for (std::string line; std::getline(in, line);)
            if (line.rfind("model name", 0) == 0)
                if (const auto colon = line.find(':'); colon != std::string::npos) {
                    const auto b = line.find_first_not_of(" \t", colon + 1);
                    return b == std::string::npos ? std::string("unknown") : line.substr(b);
                }
        return std::string("unknown");
    }();
    return model;
}

namespace {
std::atomic<int> interruptSignal{0};  // lock-free: written from a signal handler
}  // namespace

void noteInterruptSignal(int sig) { interruptSignal.store(sig, std::memory_order_relaxed); }

std::string interruptCause() {
    switch (interruptSignal.load(std::memory_order_relaxed)) {
        case SIGINT: return "SIGINT";
        case SIGTERM: return "SIGTERM";
        default: return "a cancel request";
    }
}

std::string gitRevision() {
#ifdef TESTBED_SOURCE_DIR
    std::string rev;
    if (FILE* p = popen("git -C \"" TESTBED_SOURCE_DIR "\" rev-parse --short=12 HEAD 2>/dev/null", "r")) {
        char buf[64] = {};
        if (std::fgets(buf, sizeof buf, p)) rev = buf;
        pclose(p);
    }
    while (!rev.empty() && (rev.back() == '\n' || rev.back() == '\r')) rev.pop_back();
    if (rev.empty()) return "unknown";
    // Dirty = tracked sources changed; committed outputs under results/ do not count.
    if (FILE* p = popen("git -C \"" TESTBED_SOURCE_DIR "\" status --porcelain --untracked-files=no -- . ':!results' 2>/dev/null", "r")) {
        char buf[8] = {};
        if (std::fgets(buf, sizeof buf, p)) rev += "-dirty";
        pclose(p);
    }
    return rev;
#else
    return "unknown";
#endif
}

namespace {
nlohmann::json vec(Vec3 v) { return {v.x, v.y, v.z}; }

std::string siblingPath(const std::string& exr, const std::string& suffix) {
    std::filesystem::path p(exr);
    p.replace_extension("");
    return p.string() + suffix;
}

// The spec's own values, before anything is read.
void checkSpec(const JobSpec& spec) {
    if (!spec.out.empty() && std::filesystem::path(spec.out).extension() != ".exr")
        throw std::runtime_error("--out " + spec.out + ": expected a file name ending in .exr");
    if (spec.width <= 0 || spec.height <= 0) throw std::runtime_error("--width and --height must be positive");
    if (spec.maxBounces < 0) throw std::runtime_error("--max-bounces must be >= 0");
    if (spec.render.spp <= 0 && spec.render.timeLimit <= 0) throw std::runtime_error("--spp must be positive (or give --time)");
}

// The reference image, checked to be the spec's size.
Image readReference(const JobSpec& spec) {
    if (!spec.referencePixels.empty()) {
        if (spec.referencePixels.size() != size_t(spec.width) * size_t(spec.height))
            throw std::runtime_error("reference: " + std::to_string(spec.referencePixels.size()) + " pixels, expected " +
                                     std::to_string(spec.width) + "x" + std::to_string(spec.height));
        return {spec.width, spec.height, {spec.referencePixels.begin(), spec.referencePixels.end()}, {}};
    }
    Image reference = readExr(spec.reference, {spec.maxInputBytes, uint64_t(1) << 28, spec.width, spec.height, ""});
    if (reference.width != spec.width || reference.height != spec.height)
        throw std::runtime_error("--reference " + spec.reference + ": image is " + std::to_string(reference.width) + "x" +
                                 std::to_string(reference.height) + ", expected " + std::to_string(spec.width) + "x" +
                                 std::to_string(spec.height));
    return reference;
}

// The render's film, layers and facts as a JobResult (no error, no sidecar yet).
JobResult resultOf(const RenderOutput& ro, const Scene& scene, Integrator& integrator) {
    JobResult res;
    res.stats = ro.stats;
    res.image = ro.film.image(0, ro.stats.spp);
    res.extraLayerNames = integrator.extraLayers();
    for (int l = 1; l < ro.film.layers(); ++l) res.extraLayers.push_back(ro.film.image(l, ro.stats.spp));
    double sum = 0;
    for (float v : res.image) sum += v;
    res.meanRadiance = sum / double(res.image.size());
    res.sceneFeatures = scene.features().describe();
    res.effects = integrator.effects();
    integrator.reportStats(res.integratorStats);
    return res;
}

// The JSON sidecar (also the EXR's header attributes): what was run, how, and what it measured.
nlohmann::json sidecarOf(const JobSpec& spec, const JobResult& res, const ParamMap& params, const std::string& path,
                         const SceneDesc& desc) {
    const double secs = std::max(res.stats.seconds, 1e-9);
    const auto& c = res.stats.counters;
    nlohmann::json j;
    j["integrator"] = spec.integrator;
    j["params"] = params.values();
    j["scene"] = path;
    j["scene_counts"] = {{"quads", desc.quads.size()}, {"spheres", desc.spheres.size()}, {"luminaires", desc.luminaireCount()}};
    j["scene_features"] = res.sceneFeatures;
    j["effects_simulated"] = res.effects;
    j["parts"] = nlohmann::json::object();
    for (const auto& [part, value] : res.parts) j["parts"][part] = value;
    j["forced_effects"] = {{"specular", spec.forced.specular}};
    j["seed"] = spec.seed;
    j["sampler"] = samplerName(spec.render.sampler);
    j["spp"] = res.stats.spp;
    j["time_limit_s"] = spec.render.timeLimit;
    j["width"] = spec.width;
    j["height"] = spec.height;
    j["max_bounces"] = spec.maxBounces;
    j["threads"] = spec.render.threads;
    j["threads_used"] = spec.render.threads > 0 ? spec.render.threads : tbb::info::default_concurrency();
    j["camera"] = {{"lookfrom", vec(spec.camera.lookfrom)}, {"lookat", vec(spec.camera.lookat)},
                   {"vup", vec(spec.camera.vup)}, {"vfov_deg", spec.camera.vfovDeg}};
    j["wall_time_s"] = res.stats.seconds;
    j["samples_per_s"] = double(res.stats.samples()) / secs;
    j["rays"] = c.rays;
    j["shadow_rays"] = c.shadowRays;
    j["rays_per_s"] = double(c.rays + c.shadowRays) / secs;
    if (c.mediumCollisions + c.transmittanceEstimates > 0) {
        // Media: medium vertices (real collisions) and ratio-tracked transmittances, per sample, and their tracking cost.
        const double samples = std::max(1.0, double(res.stats.samples()));
        j["media"] = {{"medium_collisions_per_sample", double(c.mediumCollisions) / samples},
                      {"transmittance_estimates_per_sample", double(c.transmittanceEstimates) / samples},
                      {"tracking_steps_per_sample", double(c.trackingSteps) / samples},
                      {"tracking_steps_per_s", double(c.trackingSteps) / secs}};
    }
    j["invalid_samples"] = c.invalidSamples;
    j["mean_radiance"] = res.meanRadiance;
    j["cancelled"] = res.stats.cancelled;
    if (res.stats.cancelled)
        j["note"] = "interrupted (" + interruptCause() + "): stopped at the end of pass " + std::to_string(res.stats.spp) +
                    "; the image holds those " + std::to_string(res.stats.spp) + " spp" +
                    (spec.render.spp > 0 ? " of the " + std::to_string(spec.render.spp) + " requested" : "");
    if (!res.integratorStats.numbers.empty() || !res.integratorStats.text.empty()) {
        nlohmann::json is = nlohmann::json::object();
        for (const auto& [k, v] : res.integratorStats.numbers) is[k] = v;
        for (const auto& [k, v] : res.integratorStats.text) is[k] = v;
        j["integrator_stats"] = is;
    }
    if (res.hasError)
        j["reference"] = {{"path", spec.referencePixels.empty() ? spec.reference : "(in memory)"}, {"rmse", res.error.rmse}, {"rmse_over_mean", res.error.rmseOverMean},
                          {"mae", res.error.mae}, {"rmse_indirect", res.error.rmseIndirect},
                          {"indirect_pixels", res.error.indirectPixels}};
    j["git_revision"] = gitRevision();
    j["node"] = {{"hostname", hostName()}, {"cpu", cpuModel()}};
    // Embree's kernels decide the bits across CPUs (core/scene/scene.cpp).
    if (const char* embree = std::getenv("TESTBED_EMBREE_CONFIG")) j["embree_config"] = embree;
    j["command_line"] = spec.commandLine;
    {
        std::time_t t = std::time(nullptr);
        char buf[32];
        std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
        j["finished_utc"] = buf;
    }
    if (!spec.out.empty()) {
        std::vector<std::string> files{spec.out, siblingPath(spec.out, ".png"), siblingPath(spec.out, ".json")};
        for (size_t l = 0; l < res.extraLayers.size(); ++l) files.push_back(siblingPath(spec.out, "." + res.extraLayerNames[l] + ".exr"));
        j["files"] = files;
    }
    return j;
}

// The EXR (sidecar facts in its header), its PNG preview, one EXR per extra layer, the sidecar.
void writeJobFiles(const JobSpec& spec, const JobResult& res, const nlohmann::json& sidecar) {
    std::filesystem::path dir = std::filesystem::path(spec.out).parent_path();
    if (!dir.empty()) std::filesystem::create_directories(dir);
    Image img{spec.width, spec.height, res.image, {}};
    for (auto& [k, v] : sidecar.items()) img.metadata[k] = v.is_string() ? v.get<std::string>() : v.dump();
    writeExr(spec.out, img);
    writePng(siblingPath(spec.out, ".png"), img, spec.white, spec.gamma);
    for (size_t l = 0; l < res.extraLayers.size(); ++l) {
        Image layer{spec.width, spec.height, res.extraLayers[l], {{"layer", res.extraLayerNames[l]}}};
        writeExr(siblingPath(spec.out, "." + res.extraLayerNames[l] + ".exr"), layer);
    }
    writeTextFile(siblingPath(spec.out, ".json"), res.sidecarJson);
}
}  // namespace

ImageError compareImages(const std::vector<float>& img, const std::vector<float>& ref, const std::vector<char>* mask) {
    ImageError e;
    double se = 0, ae = 0, sum = 0, seIndirect = 0;
    for (size_t i = 0; i < img.size(); ++i) {
        const double d = double(img[i]) - ref[i];
        se += d * d, ae += std::fabs(d), sum += ref[i];
        if (mask && (*mask)[i]) seIndirect += d * d, ++e.indirectPixels;
    }
    e.rmseIndirect = e.indirectPixels > 0 ? std::sqrt(seIndirect / e.indirectPixels) : 0;
    const double n = double(img.size());
    e.rmse = std::sqrt(se / n);
    e.mae = ae / n;
    e.rmseOverMean = sum > 0 ? e.rmse / (sum / n) : 0;
    return e;
}

PixelClasses pixelClasses(const JobSpec& spec) {
    const Scene scene(parseSceneFile(resolveScenePath(spec.scene)));
    return computePixelClasses(scene, Camera(spec.camera, spec.width, spec.height));
}

std::vector<char> indirectPixelMask(const JobSpec& spec) { return pixelClasses(spec).indirectMask(); }

std::shared_ptr<const LoadedScene> loadScene(const std::string& nameOrPath, uint64_t maxInputBytes) {
    auto s = std::make_shared<LoadedScene>();
    s->path = resolveScenePath(nameOrPath);
    s->desc = parseSceneFile(s->path, maxInputBytes);
    if (s->desc.luminaireCount() == 0) std::fprintf(stderr, "warning: %s has no luminaires; the image will be black\n", s->path.c_str());
    s->scene = std::make_unique<const Scene>(s->desc);
    return s;
}

void checkCliRanges(const JobSpec& spec) {
    require(limits::width, spec.width);
    require(limits::height, spec.height);
    require(limits::maxBounces, spec.maxBounces);
    require(limits::threads, spec.render.threads);
    // --spp may be 0 only under a time budget (time alone decides).
    if (spec.render.timeLimit == 0 || spec.render.spp != 0) require(limits::spp, spec.render.spp);
    if (spec.render.timeLimit != 0) require(limits::seconds, spec.render.timeLimit);
    require(limits::vfov, spec.camera.vfovDeg);
    const std::pair<const NumberLimit&, Vec3> vectors[] = {
        {limits::lookfrom, spec.camera.lookfrom}, {limits::lookat, spec.camera.lookat}, {limits::vup, spec.camera.vup}};
    for (const auto& [limit, v] : vectors)
        for (float c : {v.x, v.y, v.z}) require(limit, c);
    require(limits::gamma, spec.gamma);
    require(limits::white, spec.white);
}

JobResult runJob(const JobSpec& spec) {
    checkSpec(spec);
    const ParamMap params = validatedParams(spec.integrator, ParamMap::fromStrings(spec.params));
    auto integrator = makeIntegrator(spec.integrator, params);

    // The film's share first, before reading or building anything large.
    const int layers = 1 + static_cast<int>(integrator->extraLayers().size());
    const std::string runName = std::to_string(spec.width) + "x" + std::to_string(spec.height) + " with " + spec.integrator;
    const bool compare = !spec.reference.empty() || !spec.referencePixels.empty();
    MemoryBudget budget{filmBytes(spec.width, spec.height, layers, compare), 0};
    checkMemory(budget, spec.maxMemoryBytes, runName);

    const Image reference = compare ? readReference(spec) : Image{};
    const std::shared_ptr<const LoadedScene> loaded = spec.loaded ? spec.loaded : loadScene(spec.scene, spec.maxInputBytes);
    const std::string& path = loaded->path;
    const SceneDesc& desc = loaded->desc;
    const Scene& scene = *loaded->scene;
    requireSupport(spec.integrator, scene);
    const Camera camera(spec.camera, spec.width, spec.height);
    RenderContext ctx{scene, camera, spec.maxBounces, spec.forced, spec.seed};
    budget.integrator = integrator->memoryEstimate(ctx);
    checkMemory(budget, spec.maxMemoryBytes, runName);

    JobResult res = resultOf(render(ctx, *integrator, spec.render, spec.onPass), scene, *integrator);
    res.parts = partsUsed(integratorInfo(spec.integrator), params, spec.render.sampler, scene.features().media,
                          res.integratorStats);
    if (compare) {
        res.hasError = true;
        const std::vector<char> mask = computePixelClasses(scene, camera).indirectMask();
        res.error = compareImages(res.image, reference.pixels, &mask);
    }
    const nlohmann::json sidecar = sidecarOf(spec, res, params, path, desc);
    res.sidecarJson = sidecar.dump(2) + "\n";
    if (!spec.out.empty()) writeJobFiles(spec, res, sidecar);
    return res;
}

}  // namespace tb
