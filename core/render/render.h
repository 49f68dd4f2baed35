// The driver: owns tiles, passes, threads, the time budget, progress and film
// accumulation. A pass takes one sample in every pixel; the sampler of sample k
// in pixel i is Sampler(kind, seed, i, k, spp) (for independent: Rng(seed, i, k)), so the image after k passes is independent of
// the thread count and of the time budget that decided k.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include "core/render/film.h"
#include "core/render/integrator.h"
#include "core/util/stats.h"

namespace tb {

struct RenderSettings {
    int spp = 16;            // passes; with timeLimit > 0 an upper bound (0 = none)
    double timeLimit = 0;    // seconds; 0 = run exactly spp passes
    int threads = 0;         // 0 = all cores
    bool progress = false;   // progress bar with ETA on stderr
    int tileSize = 16;
    // Numbers of each pixel sample (core/sampling/sampler.h); stratified plans spp samples.
    SamplerKind sampler = kDefaultSampler;
    // Set (e.g. by a SIGINT handler) to stop after the pass under way; the
    // output then holds the passes completed, and RenderStats::cancelled is set.
    const std::atomic<bool>* cancel = nullptr;
};

struct RenderStats {
    int64_t spp = 0;
    double seconds = 0;     // wall time of the passes (excludes scene build)
    Counters counters;
    int64_t samples() const;
    int width = 0, height = 0;
    bool cancelled = false;  // stopped early through RenderSettings::cancel
};

struct RenderOutput {
    Film film;
    RenderStats stats;
};

// Called after each completed pass with (passes done, seconds so far); used by
// experiments to snapshot error-vs-time without restarting.
using PassCallback = std::function<void(const Film&, int64_t spp, double seconds)>;

RenderOutput render(const RenderContext& ctx, Integrator& integrator, const RenderSettings& settings,
                    const PassCallback& onPass = {});

}  // namespace tb
