// The contract between the driver (render.cpp: tiles, passes, threads, time
// budget, progress, film) and a light-transport algorithm, which supplies the
// per-sample kernel and, for multi-pass methods, a per-pass hook.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/scene/camera.h"
#include "core/render/film.h"
#include "core/sampling/sampler.h"
#include "core/scene/scene.h"
#include "core/util/stats.h"

namespace tb {

struct RenderContext {
    const Scene& scene;
    const Camera& camera;
    int maxBounces = 5;  // directly seen emission is bounce 0
    ForcedEffects forced;
    uint64_t seed = 1;
    // The run's sampler and planned samples per pixel (render() sets them from
    // its settings), for integrators that draw paths of their own per pass.
    SamplerKind sampler = kDefaultSampler;
    int64_t plannedSamples = 0;
};

// Where a sample's contributions go. Layer 0 is the image; others are the
// integrator's extra layers. Values are per-sample estimates of a pixel.
class SampleSink {
public:
    SampleSink(int width, int height, std::vector<Splat>* splats) : width_(width), height_(height), splats_(splats) {}
    // Light-tracing contribution to the pixel containing raster point (x, y).
    void splat(int layer, float x, float y, float v) {
        const int px = static_cast<int>(x), py = static_cast<int>(y);
        if (px < 0 || py < 0 || px >= width_ || py >= height_ || v == 0) return;
        splats_->push_back({uint32_t(layer), uint32_t(py * width_ + px), v});
    }
    // Adds v to the film's statistics slot (Integrator::statSlots); moments:
    // v to `slot` and v^2 to `slot + 1`.
    void stat(uint32_t slot, float v) {
        if (v != 0) splats_->push_back({kStatsLayer, slot, v});
    }
    void statMoments(uint32_t slot, float v) {
        if (v != 0) splats_->push_back({kMomentsLayer, slot, v});
    }
    // Contribution to the current pixel in an extra layer.
    void addPixel(int layer, float v) {
        if (v != 0) extra_.push_back({uint32_t(layer), 0, v});
    }
    std::vector<Splat>& extras() { return extra_; }

private:
    int width_, height_;
    std::vector<Splat>* splats_;
    std::vector<Splat> extra_;
};

// Facts an integrator reports about its run beyond the driver's counters
// (photon counts, map sizes, build and query times, radius schedules): they go
// to the console and to the sidecar under "integrator_stats".
struct IntegratorStats {
    std::map<std::string, double> numbers;
    std::map<std::string, std::string> text;
};

class Integrator {
public:
    virtual ~Integrator() = default;
    virtual std::string name() const = 0;
    // Names of extra film layers (written as NAME.<layer>.exr).
    virtual std::vector<std::string> extraLayers() const { return {}; }
    // Once per render, before any sample: choose code paths from the features.
    virtual void prepare(const RenderContext&) {}
    // Before each pass (one sample per pixel): photon tracing goes here.
    virtual void beginPass(const RenderContext&, int /*pass*/) {}
    // Statistics slots the film keeps for this integrator (SampleSink::stat),
    // and after each pass their sums so far, to adapt the next pass (its
    // estimate stays unbiased: what a pass uses is fixed before it starts).
    virtual size_t statSlots(const RenderContext&) const { return 0; }
    virtual void endPass(const RenderContext&, const std::vector<double>& /*stats*/, int64_t /*passesDone*/) {}
    // After each pass's samples are in the film, before endPass and the
    // snapshot: integrators whose image is not an average of passes (Markov
    // chains, rescaled as their normalisation improves) set it here.
    virtual void finishPass(Film&, int64_t /*passesDone*/) const {}
    // One camera sample through pixel (px, py); returns its layer-0 estimate.
    // Draws come from `sampler` at the dimensions of core/sampling/sampler.h's layout.
    virtual float sample(const RenderContext& ctx, int px, int py, Sampler& sampler, SampleSink& sink) const = 0;
    // What this run simulates (e.g. "nee mis specular"), reported with the run.
    virtual std::string effects() const = 0;
    // After the render: facts for the sidecar (see IntegratorStats).
    virtual void reportStats(IntegratorStats&) const {}
    // Rays traced outside the driver's tiles (in beginPass, e.g. Markov
    // chains), added to the run's counters.
    virtual Counters ownCounters() const { return {}; }
    // Bytes this integrator will allocate for itself (photon maps, buffers) on
    // this scene, so a job can refuse before allocating; 0 = negligible.
    virtual uint64_t memoryEstimate(const RenderContext&) const { return 0; }
};

}  // namespace tb
