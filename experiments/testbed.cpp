// testbed: render one scene with one integrator.
//   testbed --integrator bdpt --scene scene4.geom --spp 64 --out results/s4.exr
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <tuple>

#include <atomic>
#include <csignal>

#include <unistd.h>

#include "integrators/registry.h"
#include "experiments/harness.h"
#include "experiments/job.h"
#include "experiments/limits.h"

namespace {

tb::Vec3 toVec(const std::vector<float>& v) { return {v[0], v[1], v[2]}; }

// Range checks in plain words from the one table of limits
// (experiments/limits.h): "--width must be an integer from 1 to 65536, got 0"
// (CLI11's own range text prints DBL_MAX digit by digit). A validator sees the
// text before conversion, so "abc", "1.5" and "-1" (which CLI11 would wrap to
// 2^64 - 1 for an unsigned seed) are caught here too. The failure message
// joins "NAME: must be" into "NAME must be".
CLI::Validator checkedBy(const tb::IntegerLimit& l) {
    return CLI::Validator([l](std::string& text) { return tb::checkText(l, text).value_or(std::string()); }, tb::rangeText(l),
                          "integer range");
}
CLI::Validator checkedBy(const tb::NumberLimit& l) {
    return CLI::Validator([l](std::string& text) { return tb::checkText(l, text).value_or(std::string()); }, tb::rangeText(l),
                          "number range");
}

// First Ctrl-C: stop at the end of the pass under way and write what is done;
// second: exit at once. SIGTERM (a batch system's pre-emption or time limit,
// which may send it more than once and follows with SIGKILL) stops the same
// way; a repeated SIGTERM changes nothing. Exit status 130 either way.
std::atomic<bool> interrupted{false};
extern "C" void onSigint(int) {
    if (interrupted.exchange(true)) _exit(130);
    tb::noteInterruptSignal(SIGINT);
    const char msg[] = "\ninterrupt: stopping at the end of the current pass (Ctrl-C again to exit at once)\n";
    [[maybe_unused]] auto n = write(2, msg, sizeof msg - 1);
}
extern "C" void onSigterm(int) {
    if (interrupted.exchange(true)) return;
    tb::noteInterruptSignal(SIGTERM);
    const char msg[] = "\nSIGTERM: stopping at the end of the current pass\n";
    [[maybe_unused]] auto n = write(2, msg, sizeof msg - 1);
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"testbed: light-transport research renderer for the 1994 Eurographics rendering-workshop scenes.\n"
                 "Renders one scene with one integrator and writes FILE.exr (linear radiance), FILE.png\n"
                 "(preview) and FILE.json (everything needed to reproduce and judge the run)."};
    app.footer(tb::integratorTable(false));
    tb::JobSpec spec;
    std::vector<float> lookfrom, lookat, vup;
    std::vector<std::string> force;
    bool quiet = false, list = false, markdown = false;
    double timeLimit = 0;
    int spp = 16;
    std::string sampler = tb::samplerName(spec.render.sampler);

    const auto names = tb::integratorNames();
    app.add_option("--integrator,-i", spec.integrator, "light-transport algorithm")
        ->check(CLI::IsMember(names))
        ->capture_default_str();
    app.add_option("--scene,-s", spec.scene, "scene file, as given or in the project's scenes/ folder");
    app.add_option("--spp", spp, "samples per pixel (with --time: an upper bound)")->capture_default_str()->check(checkedBy(tb::limits::spp));
    app.add_option("--time", timeLimit, "time budget in seconds (whole passes; the run reports the spp reached)")
        ->check(checkedBy(tb::limits::seconds));
    app.add_option("--width", spec.width, "image width in pixels")->capture_default_str()->check(checkedBy(tb::limits::width));
    app.add_option("--height", spec.height, "image height in pixels")->capture_default_str()->check(checkedBy(tb::limits::height));
    app.add_option("--max-bounces", spec.maxBounces, "scattering events per path (directly seen emission is bounce 0)")
        ->capture_default_str()
        ->check(checkedBy(tb::limits::maxBounces));
    app.add_option("--seed", spec.seed, "random seed (same seed, same image, any thread count)")
        ->capture_default_str()
        ->check(checkedBy(tb::limits::seed));
    app.add_option("--sampler", sampler,
                   "numbers of each pixel sample: independent, stratified (plans --spp samples; beyond, or with --time "
                   "alone, independent) or sobol (Owen-scrambled, hash-shuffled per pixel)")
        ->check(CLI::IsMember({"independent", "stratified", "sobol"}))
        ->capture_default_str();
    app.add_option("--threads", spec.render.threads, "worker threads (0 = all cores)")->capture_default_str()->check(checkedBy(tb::limits::threads));
    app.add_option("--lookfrom", lookfrom, "eye position X Y Z (default 2.6 2.04 -2.8)")->expected(3)->check(checkedBy(tb::limits::lookfrom));
    app.add_option("--lookat", lookat, "point looked at X Y Z (default 0 0.8 0)")->expected(3)->check(checkedBy(tb::limits::lookat));
    app.add_option("--vup", vup, "view-up vector X Y Z (default 0 1 0)")->expected(3)->check(checkedBy(tb::limits::vup));
    app.add_option("--vfov", spec.camera.vfovDeg, "vertical field of view in degrees")->capture_default_str()->check(checkedBy(tb::limits::vfov));
    app.add_option("--out,-o", spec.out, "output EXR (PNG preview and JSON sidecar are written beside it); "
                                          "default SCENE_INTEGRATOR.exr");
    app.add_option("--param,-p", spec.params, "integrator parameter key=value (repeatable; see below)");
    app.add_option("--gamma", spec.gamma, "PNG preview gamma (EXR is always linear)")->capture_default_str()->check(checkedBy(tb::limits::gamma));
    app.add_option("--white", spec.white, "radiance mapped to white in the PNG preview")->capture_default_str()->check(checkedBy(tb::limits::white));
    app.add_option("--force-effects", force, "simulate effects the scene analysis would skip (for measurements): specular")
        ->check(CLI::IsMember({"specular"}));
    app.add_option("--reference", spec.reference, "EXR of the same size to compare with: RMSE goes to stdout and the sidecar")
        ->check(CLI::ExistingFile);
    // Hostile input: bounds checked before work starts.
    uint64_t maxInputMb = tb::kDefaultMaxInputBytes >> 20, maxMemoryMb = 0;
    app.add_option("--max-input-mb", maxInputMb, "largest input file (scene, reference) read, in MiB")
        ->capture_default_str()
        ->check(checkedBy(tb::limits::maxInputMb));
    app.add_option("--max-memory", maxMemoryMb, "refuse a run whose estimated memory exceeds this many MiB (default: MemAvailable)")
        ->check(checkedBy(tb::limits::maxMemoryMb));
    app.add_flag("--quiet,-q", quiet, "no progress bar");
    app.add_flag("--list", list, "list integrators and their parameters, then exit");
    app.add_flag("--markdown", markdown, "with --list: the README's integrator tables (markdown)");
    // The experiment harness (experiments/harness.h): --out is then a folder.
    std::string experiment, shard;
    std::vector<std::string> mergeDirs;
    bool quick = false, status = false;
    app.add_option("--experiment", experiment, "run an experiment config (TOML) into --out DIR (results/NAME/)")->check(CLI::ExistingFile);
    app.add_option("--shard", shard, "with --experiment: run only share I of N (I/N), merge later");
    app.add_flag("--quick", quick, "with --experiment: the config's [quick] variant");
    app.add_flag("--status", status, "with --experiment: print what of it (of the shard with --shard) is finished in --out DIR, as JSON; render nothing");
    app.add_option("--merge-results", mergeDirs, "merge shard folders into --out DIR and finish them (CSV, images, plots, summary)");

    // An unknown flag is an error that lists the valid ones.
    app.failure_message([](const CLI::App* a, const CLI::Error& e) {
        std::string msg = CLI::FailureMessage::simple(a, e);
        if (dynamic_cast<const CLI::ValidationError*>(&e))
            if (const auto at = msg.find(": must be "); at != std::string::npos) msg.erase(at, 1);
        if (dynamic_cast<const CLI::ExtrasError*>(&e)) {
            msg += "Valid flags:";
            for (const CLI::Option* o : a->get_options()) msg += " " + o->get_name();
            msg += "\n";
        }
        return msg;
    });
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    if (list) {
        std::cout << tb::integratorTable(markdown);
        return 0;
    }
    std::signal(SIGINT, onSigint);
    std::signal(SIGTERM, onSigterm);
    if (status && experiment.empty()) {
        std::cerr << "error: --status goes with --experiment\n";
        return 2;
    }
    if (!experiment.empty() || !mergeDirs.empty()) {
        tb::HarnessOptions h{experiment, spec.out, 1, 1, quick, quiet, &interrupted};
        try {
            if (!shard.empty()) std::tie(h.shardIndex, h.shardCount) = tb::parseShard(shard);
            if (!experiment.empty() && !mergeDirs.empty()) throw std::runtime_error("--experiment and --merge-results: give one of them");
        } catch (const std::exception& e) {
            std::fprintf(stderr, "error: %s\n", e.what());
            return 2;
        }
        if (status) return tb::experimentStatus(h);
        return experiment.empty() ? tb::mergeResults(mergeDirs, spec.out, h) : tb::runExperiment(h);
    }
    if (!shard.empty() || quick) {
        std::cerr << "error: --shard and --quick go with --experiment\n";
        return 2;
    }
    if (spec.scene.empty()) {
        std::cerr << "error: --scene is required (e.g. --scene scene4.geom)\nRun with --help for more information.\n";
        return 2;
    }
    if (!lookfrom.empty()) spec.camera.lookfrom = toVec(lookfrom);
    if (!lookat.empty()) spec.camera.lookat = toVec(lookat);
    if (!vup.empty()) spec.camera.vup = toVec(vup);
    for (const auto& f : force)
        if (f == "specular") spec.forced.specular = true;
    spec.render.spp = spp;
    spec.render.sampler = tb::parseSamplerKind(sampler);
    spec.maxInputBytes = maxInputMb << 20;
    spec.maxMemoryBytes = maxMemoryMb << 20;
    spec.render.timeLimit = timeLimit;
    if (timeLimit > 0 && app.count("--spp") == 0) spec.render.spp = 0;  // time alone decides
    spec.render.progress = !quiet;
    spec.render.cancel = &interrupted;
    if (spec.out.empty()) {
        std::string stem = spec.scene.substr(spec.scene.find_last_of('/') + 1);
        stem = stem.substr(0, stem.find_last_of('.'));
        spec.out = stem + "_" + spec.integrator + ".exr";
    }
    for (int i = 0; i < argc; ++i) spec.commandLine += (i ? " " : "") + std::string(argv[i]);

    try {
        const tb::JobResult r = tb::runJob(spec);
        const double secs = std::max(r.stats.seconds, 1e-9);
        const auto& c = r.stats.counters;
        std::printf("integrator   %s\n", spec.integrator.c_str());
        std::printf("scene        %s  (%s)\n", spec.scene.c_str(), r.sceneFeatures.c_str());
        std::printf("effects      %s\n", r.effects.c_str());
        if (tb::partOf(tb::integratorInfo(spec.integrator), tb::PartKind::Sampler).applies)
            std::printf("sampler      %s\n", tb::samplerName(spec.render.sampler));
        else
            std::printf("sampler      none (%s)\n", tb::partOf(tb::integratorInfo(spec.integrator), tb::PartKind::Sampler).note.c_str());
        std::printf("image        %dx%d, %lld spp, max bounces %d, seed %llu\n", spec.width, spec.height,
                    (long long)r.stats.spp, spec.maxBounces, (unsigned long long)spec.seed);
        std::printf("time         %.3f s, %.3g samples/s, %.3g rays/s (%llu closest + %llu shadow)\n", r.stats.seconds,
                    double(r.stats.samples()) / secs, double(c.rays + c.shadowRays) / secs, (unsigned long long)c.rays,
                    (unsigned long long)c.shadowRays);
        std::printf("mean         %.6g\n", r.meanRadiance);
        for (const auto& [k, v] : r.integratorStats.numbers) std::printf("stat         %s = %.6g\n", k.c_str(), v);
        for (const auto& [k, v] : r.integratorStats.text) std::printf("stat         %s = %s\n", k.c_str(), v.c_str());
        if (r.hasError)
            std::printf("vs reference rmse %.6g, rmse / mean(reference) %.6g, mae %.6g; rmse %.6g over the %d pixels not seeing a luminaire\n",
                        r.error.rmse, r.error.rmseOverMean, r.error.mae, r.error.rmseIndirect, r.error.indirectPixels);
        if (c.invalidSamples) std::printf("WARNING      %llu invalid (NaN/Inf/negative) samples dropped\n", (unsigned long long)c.invalidSamples);
        std::printf("wrote        %s (+ .png, .json)\n", spec.out.c_str());
        if (r.stats.cancelled) {
            std::printf("interrupted  stopped by %s after %lld spp (noted in the sidecar)\n", tb::interruptCause().c_str(), (long long)r.stats.spp);
            return 130;
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 1;
    }
    return 0;
}
