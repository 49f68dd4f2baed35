// One float channel per pixel, accumulated in double, in one or more layers
// (layer 0 is the image; integrators may add research layers, e.g. BDPT's
// per-strategy images). Camera samples add to their own pixel; splats (light
// tracing) are buffered per tile and merged in tile order, so the result is
// bit-identical for any thread count.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace tb {

struct Splat {
    uint32_t layer;
    uint32_t pixel;
    float value;
};
// A splat with this layer adds to slot `pixel` of the film's statistics
// (integrator-defined sums, e.g. variance-aware MIS), not to an image.
constexpr uint32_t kStatsLayer = 0xffffffffu;
// ... and this one adds value to slot `pixel` and value^2 to the next (first
// and second moments in one splat).
constexpr uint32_t kMomentsLayer = 0xfffffffeu;

class Film {
public:
    Film(int width, int height, int layers = 1);
    int width() const { return width_; }
    int height() const { return height_; }
    int layers() const { return static_cast<int>(sum_.size()); }
    void add(int layer, int pixel, double v) { sum_[layer][pixel] += v; }
    // The layer's image after `passes` passes is `values` (the sums become passes x values).
    void setLayer(int layer, const std::vector<double>& values, int64_t passes) {
        for (size_t i = 0; i < values.size(); ++i) sum_[layer][i] = values[i] * double(passes);
    }
    void addSplats(const std::vector<Splat>& s);
    // Pixel values for `spp` samples per pixel (camera sums and splats alike
    // are per-sample-per-pixel estimates).
    std::vector<float> image(int layer, int64_t spp) const;
    // The running sums themselves (per-pass values for variance estimates).
    const std::vector<double>& sums(int layer) const { return sum_[layer]; }
    // Integrator statistics, merged like splats (deterministic order).
    void resizeStats(size_t slots) { stats_.assign(slots, 0.0); }
    const std::vector<double>& stats() const { return stats_; }

private:
    int width_, height_;
    std::vector<std::vector<double>> sum_;
    std::vector<double> stats_;
};

}  // namespace tb
