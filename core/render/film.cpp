#include "core/render/film.h"

namespace tb {

Film::Film(int width, int height, int layers)
    : width_(width), height_(height), sum_(layers, std::vector<double>(size_t(width) * height, 0.0)) {}

void Film::addSplats(const std::vector<Splat>& s) {
    for (const Splat& sp : s) {
        if (sp.layer == kStatsLayer) {
            stats_[sp.pixel] += sp.value;
        } else if (sp.layer == kMomentsLayer) {
            stats_[sp.pixel] += sp.value;
            stats_[sp.pixel + 1] += double(sp.value) * sp.value;
        } else {
            sum_[sp.layer][sp.pixel] += sp.value;
        }
    }
}

std::vector<float> Film::image(int layer, int64_t spp) const {
    std::vector<float> out(sum_[layer].size());
    const double inv = spp > 0 ? 1.0 / double(spp) : 0.0;
    for (size_t i = 0; i < out.size(); ++i) out[i] = static_cast<float>(sum_[layer][i] * inv);
    return out;
}

}  // namespace tb
