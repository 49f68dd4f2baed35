#include "bdpt.h"

#include <cmath>
#include <stdexcept>

#include "../core/emission_mis.h"
#include "../core/subpath.h"

namespace tb {

namespace {

class Bdpt final : public Integrator {
public:
    explicit Bdpt(const ParamMap& p)
        : strategies_(p.getBool("strategies")), strategiesMax_(p.getInt("strategies_max")),
          emission_(parseEmissionMode(p.getString("emission"), "emission")) {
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

    std::string effects() const override {
        std::string e = std::string("all-strategies mis(") + (exponent_ == 2 ? "power" : "balance") + ")";
        e += specular_ ? " specular-paths" : " diffuse-only-paths";
        e += std::string(" emission(") + emissionModeName(emission_) + ")";
        if (strategies_) e += " strategy-images";
        return e;
    }

    void beginPass(const RenderContext& ctx, int pass) override {
        if (emission_ == EmissionMode::Footprint && (pass == 0 || !footprint_.builtFor(ctx.camera)))
            footprint_.build(ctx.scene, ctx.camera);
    }

    void reportStats(IntegratorStats& st) const override {
        st.text["emission"] = emissionModeName(emission_);
        if (emission_ != EmissionMode::Footprint) return;
        st.numbers["footprint_pixels_camera_only"] = footprint_.pixelsCameraOnly();
        st.numbers["footprint_pixels_edge"] = footprint_.pixelsMixed();
        st.numbers["footprint_probe_rays"] = double(footprint_.probeRays());
        st.numbers["footprint_probe_s"] = footprint_.buildSeconds();
    }

    uint64_t memoryEstimate(const RenderContext& ctx) const override {
        return emission_ == EmissionMode::Footprint
                   ? EmissionFootprint::bytesFor(ctx.camera.width(), ctx.camera.height())
                   : 0;
    }

    // Whether the footprint model gives (1, 1) weight 0 for a light point at p.
    bool cameraOnlyAt(const RenderContext& ctx, Vec3 p) const {
        if (!footprint_.builtFor(ctx.camera)) throw std::logic_error("bdpt: footprint table not built (beginPass not called)");
        const auto cc = ctx.camera.connect(p);
        return cc && std::isinf(footprint_.kappa(cc->rasterX, cc->rasterY));
    }

    // Weight of a two-vertex path (directly seen emission), emission_mis.h.
    float twoVertexMis(const RenderContext& ctx, const Subpath& light, int s, const Subpath& camera, float x,
                       float y, PathDensities& dens) const {
        if (emission_ == EmissionMode::Camera || emission_ == EmissionMode::Light)
            return twoVertexWeight(dens, s, emission_, exponent_, 1);
        if (emission_ == EmissionMode::Footprint && !footprint_.builtFor(ctx.camera))
            throw std::logic_error("bdpt: footprint table not built (beginPass not called)");
        connectionDensities(ctx, light, s, camera, 2 - s, dens);
        return twoVertexWeight(dens, s, emission_, exponent_,
                               emission_ == EmissionMode::Footprint ? footprint_.kappa(x, y) : 1.0f);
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
                    // pbrt's choice: the (1, 1) connection is not even traced.
                    if (n == 2 && emission_ == EmissionMode::Camera && !strategies_) continue;
                    // Nor where the footprint model gives it weight 0 (kappa = inf).
                    if (n == 2 && emission_ == EmissionMode::Footprint && !strategies_ && cameraOnlyAt(ctx, light.v[0].p))
                        continue;
                    const CameraSplat c = connectToCamera(ctx, light, s);
                    if (c.value <= 0) continue;
                    float w;
                    if (n == 2) {
                        w = twoVertexMis(ctx, light, s, camera, c.x, c.y, dens);
                    } else {
                        connectionDensities(ctx, light, s, camera, t, dens);
                        w = misWeight(dens, s, exponent_);
                    }
                    sink.splat(0, c.x, c.y, w * c.value);
                    if (strategies_ && n <= strategiesMax_) {
                        sink.splat(layerIndex_[n][s], c.x, c.y, w * c.value);
                        sink.splat(layerIndex_[n][s] + 1, c.x, c.y, c.value);
                    }
                    continue;
                }
                const float value = connectContribution(ctx, light, s, camera, t);
                if (value <= 0) continue;
                float w;
                if (n == 2) {
                    w = twoVertexMis(ctx, light, s, camera, float(px) + 0.5f, float(py) + 0.5f, dens);
                } else {
                    connectionDensities(ctx, light, s, camera, t, dens);
                    w = misWeight(dens, s, exponent_);
                }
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
    EmissionMode emission_;
    float exponent_ = 2;
    EmissionFootprint footprint_;
    bool specular_ = true;
    std::vector<std::string> layers_;
    int layerIndex_[13][13] = {};
};

}  // namespace

std::vector<ParamSpec> bdptParams() {
    return {{"mis", "balance", "MIS heuristic: balance or power (beta = 2)"},
            {"strategies", "false", "also write weighted and unweighted images of every strategy (s, t)"},
            {"strategies_max", "5", "longest path, in vertices s + t, with strategy images"},
            {"emission", "footprint", "directly seen emission (two-vertex paths): footprint, veach, camera or light"}};
}

std::unique_ptr<Integrator> makeBdpt(const ParamMap& params) { return std::make_unique<Bdpt>(params); }

}  // namespace tb
