#include "integrators/bidirectional/bdpt.h"

#include <cmath>
#include <stdexcept>

#include "integrators/bidirectional/emission_mis.h"
#include "core/lights/emission.h"
#include "core/lights/image_emission.h"
#include "core/lights/light_cache.h"
#include "core/lights/light_sampler.h"
#include "integrators/bidirectional/subpath.h"
#include "integrators/bidirectional/variance_mis.h"

namespace tb {

namespace {

class Bdpt final : public BdptStrategies {
public:
    explicit Bdpt(const ParamMap& p)
        : strategies_(p.getBool("strategies")), strategiesMax_(p.getInt("strategies_max")),
          lightKind_(lightSamplerFrom(p)),
          emissionKind_(lightPathsFrom(p)),
          emissionMode_(parseEmissionMode(p.getString("emission"), "emission")), vmis_(p.getBool("vmis")) {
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
        media_ = !ctx.scene.media().empty();
        lights_ = std::make_unique<LightSampler>(ctx.scene, lightKind_);
        emission_ = std::make_unique<EmissionDistribution>(ctx.scene);
        // Strategy s = 1 gets its own light point whenever its light choice
        // differs from the light subpath's (one-light scenes: never).
        resample_ = ctx.scene.lightCount() > 1 &&
                    (lights_->kind() != LightSamplerKind::Power || emissionKind_ != EmissionKind::Power);
        if (vmis_) variance_.init(ctx.camera.width(), ctx.camera.height(), ctx.maxBounces + 2);
    }
    size_t statSlots(const RenderContext&) const override { return vmis_ ? variance_.slots() : 0; }
    void endPass(const RenderContext&, const std::vector<double>& stats, int64_t passesDone) override {
        if (vmis_) variance_.update(stats, passesDone);
    }
    // The driver's splat buffers: per sample at most one t = 1 splat per light
    // vertex, three with strategy images (image, weighted, unweighted), kept for a pass.
    uint64_t memoryEstimate(const RenderContext& ctx) const override {
        return uint64_t(ctx.camera.width()) * ctx.camera.height() * uint64_t(ctx.maxBounces + 1) * (strategies_ ? 3 : 1) *
               sizeof(Splat) +
               (emissionMode_ == EmissionMode::Footprint ? EmissionFootprint::bytesFor(ctx.camera.width(), ctx.camera.height()) : 0) +
               // variance-aware MIS: one moments splat per camera strategy and sample, and its sums
               (vmis_ ? uint64_t(ctx.camera.width()) * ctx.camera.height() *
                            (uint64_t(ctx.maxBounces + 2) * (ctx.maxBounces + 3) / 2 * sizeof(Splat) + 8) : 0);
    }

    std::string effects() const override {
        std::string e = std::string("all-strategies mis(") + (exponent_ == 2 ? "power" : "balance") + ")";
        e += specular_ ? " specular-paths" : " diffuse-only-paths";
        e += std::string(" emission(") + emissionModeName(emissionMode_) + ")";
        if (vmis_) e += " variance-aware-mis";
        if (strategies_) e += " strategy-images";
        if (media_) e += " media(medium-vertices, delta+ratio-tracking)";
        if (resample_)
            e += lights_->effect() + " light-paths(" + emissionName(emissionKind_) + ")";
        return e;
    }

    void beginPass(const RenderContext& ctx, int pass) override {
        // The emission estimate runs inside the first pass, so its time counts.
        if (pass == 0 && emissionKind_ == EmissionKind::Image && ctx.scene.lightCount() > 1)
            emission_ = imageDrivenEmission(ctx, *lights_, kEmissionPaths, kEmissionPowerFloor);
        if (emissionMode_ == EmissionMode::Footprint && (pass == 0 || !footprint_.builtFor(ctx.camera)))
            footprint_.build(ctx.scene, ctx.camera);
    }

    void reportStats(IntegratorStats& st) const override {
        if (lights_) {
            reportLightSampler(*lights_, st);
            reportLightPaths(*emission_, st);
        }
        st.text["emission"] = emissionModeName(emissionMode_);
        if (vmis_) {
            st.numbers["vmis_passes_measured"] = double(variance_.passesUsed());
            st.numbers["vmis_blocks_adapted"] = variance_.blocksAdapted();
        }
        if (emissionMode_ != EmissionMode::Footprint) return;
        footprint_.report(st);
    }

    // Weight of a two-vertex path (directly seen emission), emission_mis.h.
    float twoVertexMis(const RenderContext& ctx, const Subpath& light, int s, const Subpath& camera, float x,
                       float y, PathDensities& dens) const {
        if (emissionMode_ == EmissionMode::Camera || emissionMode_ == EmissionMode::Light)
            return twoVertexWeight(dens, s, emissionMode_, exponent_, 1);
        if (emissionMode_ == EmissionMode::Footprint && !footprint_.builtFor(ctx.camera))
            throw std::logic_error("bdpt: footprint table not built (beginPass not called)");
        connectionDensities(ctx, light, s, camera, 2 - s, dens);
        if (resample_) vertex0Densities(light, s, camera, 2 - s, 0, dens);  // s = 0: the emission density of vertex 0
        return twoVertexWeight(dens, s, emissionMode_, exponent_,
                               emissionMode_ == EmissionMode::Footprint ? footprint_.kappa(x, y) : 1.0f);
    }

    float sample(const RenderContext& ctx, int px, int py, Sampler& sampler, SampleSink& sink) const override {
        thread_local Subpath camera, light;
        const int maxVertices = ctx.maxBounces + 2;
        const Vec2 uf = sampler.get2D(dims::kFilm);
        const float cx = float(px) + uf.x, cy = float(py) + uf.y;  // raster point of every t >= 2 path
        cameraSubpath(ctx, cx, cy, sampler, maxVertices, specular_, camera);
        const bool collect = vmis_ && variance_.collecting();
        lightSubpath(ctx, sampler, maxVertices - 1, specular_, light,
                     emission_->kind() == EmissionKind::Power ? nullptr : emission_.get());
        // Strategy 1's density for the light subpath's vertex 0, from its vertex 1 (for all s >= 2).
        const float lightPathS1 =
            resample_ && light.size >= 2 ? lights_->pdfA(light.v[1].p, light.v[1].ng, light.v[0].prim) : -1.0f;
        float s1PdfA = -1;  // the light sampler's density of the current s = 1 light point
        float L = 0;
        for (int t = 1; t <= camera.size; ++t) {
            for (int s = 0; s <= light.size; ++s) {
                const int n = s + t;
                if (n < 2 || n > maxVertices) continue;
                if (s == 0 && t == 1) continue;
                const Connection c = connect(ctx, sampler, camera, light, lightPathS1, s1PdfA, s, t, px, py, cx, cy);
                if (c.value <= 0) continue;
                if (t == 1) {
                    sink.splat(0, c.x, c.y, c.w * c.value);
                    if (strategies_ && n <= strategiesMax_) {
                        sink.splat(layerIndex_[n][s], c.x, c.y, c.w * c.value);
                        sink.splat(layerIndex_[n][s] + 1, c.x, c.y, c.value);
                    }
                    continue;
                }
                if (collect && n > 2) {
                    const int64_t k = variance_.slot(cx, cy, n, s, 0);
                    if (k >= 0) sink.statMoments(uint32_t(k), c.value);
                }
                L += c.w * c.value;
                if (strategies_ && n <= strategiesMax_) {
                    sink.addPixel(layerIndex_[n][s], c.w * c.value);
                    sink.addPixel(layerIndex_[n][s] + 1, c.value);
                }
            }
        }
        return L;
    }

    // One strategy of bdpt for multiplexed MLT: subpaths of exactly t camera
    // and s light vertices from `sampler`, the path's MIS-weighted value.
    StrategySample strategy(const RenderContext& ctx, Sampler& sampler, float cx, float cy, int s, int t) const override {
        thread_local Subpath camera, light;
        cameraSubpath(ctx, cx, cy, sampler, t, specular_, camera);
        if (camera.size < t) return {};
        // s = 1 from the light sampler (t >= 2) needs no light subpath.
        const bool ownS1 = resample_ && s == 1 && t >= 2;
        light.size = 0;
        if (s > 0 && !ownS1) lightSubpath(ctx, sampler, s, specular_, light,
                                          emission_->kind() == EmissionKind::Power ? nullptr : emission_.get());
        if (light.size < s && !ownS1) return {};
        const float lightPathS1 =
            resample_ && light.size >= 2 ? lights_->pdfA(light.v[1].p, light.v[1].ng, light.v[0].prim) : -1.0f;
        float s1PdfA = -1;
        const int px = std::min(int(cx), ctx.camera.width() - 1), py = std::min(int(cy), ctx.camera.height() - 1);
        const Connection c = connect(ctx, sampler, camera, light, lightPathS1, s1PdfA, s, t, px, py, cx, cy);
        if (!(c.value > 0)) return {};
        return {c.w * c.value, c.x, c.y};
    }

    const EmissionDistribution& lightPaths() const override { return *emission_; }
    const LightSampler& lightSampler() const override { return *lights_; }

private:
    // Strategy (s, t) of the current subpaths: its unweighted value, its MIS
    // weight and the raster point it belongs to (t = 1: where it splats).
    struct Connection {
        float value = 0, w = 0, x = 0, y = 0;
    };
    Connection connect(const RenderContext& ctx, Sampler& sampler, const Subpath& camera, const Subpath& light,
                       float lightPathS1, float& s1PdfA, int s, int t, int px, int py, float cx, float cy) const {
        thread_local Subpath light1;
        thread_local PathDensities dens;
        const int n = s + t;
        if (s == 0 && (camera.v[t - 1].inMedium() || !camera.v[t - 1].material->isEmissive())) return {};
        const Subpath* lightPath = &light;
        if (resample_ && s == 1 && t >= 2) {
            // s = 1 with its own light point, chosen by the light sampler at the camera vertex.
            // At camera vertex t - 1, bounce t - 2: pt's next-event slots.
            const float uL = sampler.get1D(dims::camera(t - 2, dims::kLightChoice));
            const Vec2 u = sampler.get2D(dims::camera(t - 2, dims::kLightPoint));
            const PathVertex& pt = camera.v[t - 1];
            if (pt.delta) return {};
            const LightPoint lp = lights_->sampleLightPoint(pt.p, pt.ng, uL, u);
            if (!(lp.pdfA > 0)) return {};
            lightVertexFromSampler(ctx, lp, emission_->pdfA(lp.prim), light1);
            lightPath = &light1;
            s1PdfA = lp.pdfA;
        }
        if (t == 1) {
            // pbrt's choice: the (1, 1) connection is not even traced.
            if (n == 2 && emissionMode_ == EmissionMode::Camera && !strategies_) return {};
            // Nor where the footprint model gives it weight 0 (kappa = inf).
            if (n == 2 && emissionMode_ == EmissionMode::Footprint && !strategies_ && footprint_.cameraOnlyAt(ctx.camera, light.v[0].p))
                return {};
            const CameraSplat c = connectToCamera(ctx, light, s, &sampler.rng());
            if (c.value <= 0) return {};
            float w;
            if (n == 2) {
                w = twoVertexMis(ctx, light, s, camera, c.x, c.y, dens);
            } else {
                connectionDensities(ctx, light, s, camera, t, dens);
                if (resample_) vertex0Densities(light, s, camera, t, lightPathS1, dens);
                // t = 1 keeps c = 1 (variance_mis.h): nothing to measure
                w = misWeight(dens, s, exponent_, vmis_ ? variance_.scales(c.x, c.y, n) : nullptr);
            }
            return {c.value, w, c.x, c.y};
        }
        const float value = connectContribution(ctx, *lightPath, s, camera, t, &sampler.rng());
        if (value <= 0) return {};
        float w;
        if (n == 2) {
            w = twoVertexMis(ctx, light, s, camera, float(px) + 0.5f, float(py) + 0.5f, dens);
        } else {
            connectionDensities(ctx, *lightPath, s, camera, t, dens);
            if (resample_) vertex0Densities(*lightPath, s, camera, t, s == 1 ? s1PdfA : lightPathS1, dens);
            w = misWeight(dens, s, exponent_, vmis_ ? variance_.scales(cx, cy, n) : nullptr);
        }
        return {value, w, cx, cy};
    }

    static constexpr int kEmissionPaths = 16384;
    static constexpr float kEmissionPowerFloor = 0.1f;

    // With a light sampler, vertex 0 has two densities: the light sampler's
    // from vertex 1 (strategy s = 1) and the emission distribution's (s = 0
    // and s >= 2, where the light subpath or the camera path supplies it).
    // `known` is that density when the caller has it (s = 1: sampled; s >= 2: once per light subpath).
    void vertex0Densities(const Subpath& light, int s, const Subpath& camera, int t, float known,
                          PathDensities& d) const {
        if (s == 0) d.pL[0] = emission_->pdfA(camera.v[t - 1].prim);
        if (s + t < 3) return;  // strategy 1 is then (1, 1): the light subpath's own vertex
        if (s >= 1) {
            d.pL0s1 = known;
            return;
        }
        const PathVertex &x0 = camera.v[t - 1], &x1 = camera.v[t - 2];
        d.pL0s1 = lights_->pdfA(x1.p, x1.ng, x0.prim);
    }

    bool strategies_;
    int strategiesMax_;
    LightSamplerKind lightKind_;
    EmissionKind emissionKind_;
    std::unique_ptr<LightSampler> lights_;
    std::unique_ptr<EmissionDistribution> emission_;
    bool resample_ = false;
    EmissionMode emissionMode_;
    float exponent_ = 2;
    EmissionFootprint footprint_;
    bool vmis_ = false;
    VarianceMis variance_;
    bool specular_ = true;
    bool media_ = false;
    std::vector<std::string> layers_;
    int layerIndex_[13][13] = {};
};

}  // namespace

std::vector<ParamSpec> bdptParams() {
    return {{"mis", "balance", "MIS heuristic: balance or power (beta = 2)"},
            {"strategies", "false", "also write weighted and unweighted images of every strategy (s, t)"},
            {"strategies_max", "5", "longest path, in vertices s + t, with strategy images"},
            lightSamplerParam(),
            lightPathsParam(),
            {"emission", "footprint", "directly seen emission (two-vertex paths): footprint, veach, camera or light"},
            {"vmis", "true", "variance-aware MIS for paths of 3-8 vertices: camera strategies' densities scaled by m2 / (m2 - mu^2), measured"}};
}

std::unique_ptr<Integrator> makeBdpt(const ParamMap& params) { return std::make_unique<Bdpt>(params); }
std::unique_ptr<BdptStrategies> makeBdptStrategies(const ParamMap& params) { return std::make_unique<Bdpt>(params); }

}  // namespace tb
