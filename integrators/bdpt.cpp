#include "bdpt.h"

#include <stdexcept>

#include "../core/subpath.h"

namespace tb {

namespace {

class Bdpt final : public Integrator {
public:
    explicit Bdpt(const ParamMap& p)
        : strategies_(p.getBool("strategies")), strategiesMax_(p.getInt("strategies_max")) {
        const std::string mis = p.getString("mis");
        if (mis == "power") exponent_ = 2;
        else if (mis == "balance") exponent_ = 1;
        else throw ParamError("parameter 'mis': expected power or balance, got '" + mis + "'");
        if (strategiesMax_ < 2 || strategiesMax_ > 12) throw ParamError("parameter 'strategies_max': expected 2..12");
        if (strategies_)
            for (int n = 2; n <= strategiesMax_; ++n)
                for (int s = 0; s < n; ++s) {
                    const int t = n - s;
                    // Appended piecewise: GCC 12 warns falsely (-Wrestrict, bug 105329) on "s" + to_string(s).
                    std::string id = "s";
                    id += std::to_string(s);
                    id += "_t";
                    id += std::to_string(t);
                    layerIndex_[n][s] = static_cast<int>(layers_.size()) + 1;
                    layers_.push_back(id + "_w");
                    layers_.push_back(id + "_u");
                }
    }

    std::string name() const override { return "bdpt"; }
    std::vector<std::string> extraLayers() const override { return layers_; }

    void prepare(const RenderContext& ctx) override {
        if (ctx.maxBounces + 2 > kMaxPathVertices) throw ParamError("bdpt supports --max-bounces up to 64");
        specular_ = ctx.scene.features().specular() || ctx.forced.specular;
    }
    // The driver's splat buffers: per sample at most one t = 1 splat per light
    // vertex, three with strategy images (image, weighted, unweighted), kept for a pass.
    uint64_t memoryEstimate(const RenderContext& ctx) const override {
        return uint64_t(ctx.camera.width()) * ctx.camera.height() * uint64_t(ctx.maxBounces + 1) * (strategies_ ? 3 : 1) *
               sizeof(Splat);
    }

    std::string effects() const override {
        std::string e = std::string("all-strategies mis(") + (exponent_ == 2 ? "power" : "balance") + ")";
        e += specular_ ? " specular-paths" : " diffuse-only-paths";
        if (strategies_) e += " strategy-images";
        return e;
    }

    float sample(const RenderContext& ctx, int px, int py, Rng& rng, SampleSink& sink) const override {
        thread_local Subpath camera, light;
        thread_local PathDensities dens;
        const int maxVertices = ctx.maxBounces + 2;
        const float ux = rng.uniform(), uy = rng.uniform();
        cameraSubpath(ctx, float(px) + ux, float(py) + uy, rng, maxVertices, specular_, camera);
        lightSubpath(ctx, rng, maxVertices - 1, specular_, light);
        float L = 0;
        for (int t = 1; t <= camera.size; ++t) {
            for (int s = 0; s <= light.size; ++s) {
                const int n = s + t;
                if (n < 2 || n > maxVertices) continue;
                if (s == 0 && t == 1) continue;
                if (s == 0 && !camera.v[t - 1].material->isEmissive()) continue;
                if (t == 1) {
                    const CameraSplat c = connectToCamera(ctx, light, s);
                    if (c.value <= 0) continue;
                    connectionDensities(ctx, light, s, camera, t, dens);
                    const float w = misWeight(dens, s, exponent_);
                    sink.splat(0, c.x, c.y, w * c.value);
                    if (strategies_ && n <= strategiesMax_) {
                        sink.splat(layerIndex_[n][s], c.x, c.y, w * c.value);
                        sink.splat(layerIndex_[n][s] + 1, c.x, c.y, c.value);
                    }
                    continue;
                }
                const float value = connectContribution(ctx, light, s, camera, t);
                if (value <= 0) continue;
                connectionDensities(ctx, light, s, camera, t, dens);
                const float w = misWeight(dens, s, exponent_);
                L += w * value;
                if (strategies_ && n <= strategiesMax_) {
                    sink.addPixel(layerIndex_[n][s], w * value);
                    sink.addPixel(layerIndex_[n][s] + 1, value);
                }
            }
        }
        return L;
    }

private:
    bool strategies_;
    int strategiesMax_;
    float exponent_ = 2;
    bool specular_ = true;
    std::vector<std::string> layers_;
    int layerIndex_[13][13] = {};
};

}  // namespace

std::vector<ParamSpec> bdptParams() {
    return {{"mis", "power", "MIS heuristic: power (beta = 2) or balance"},
            {"strategies", "false", "also write weighted and unweighted images of every strategy (s, t)"},
            {"strategies_max", "5", "longest path, in vertices s + t, with strategy images"}};
}

std::unique_ptr<Integrator> makeBdpt(const ParamMap& params) { return std::make_unique<Bdpt>(params); }

}  // namespace tb
