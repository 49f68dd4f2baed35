#include "integrators/bidirectional/vcm.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/lights/emission.h"
#include "core/lights/light_cache.h"
#include "core/lights/light_sampler.h"
#include "core/photon_map/photon_map.h"
#include "core/scene/phase.h"
#include "integrators/bidirectional/bdpt.h"
#include "integrators/bidirectional/emission_mis.h"
#include "core/lights/image_emission.h"
#include "integrators/bidirectional/merge_choice.h"
#include "integrators/bidirectional/subpath.h"
#include "integrators/bidirectional/variance_mis.h"
#include "integrators/bidirectional/vcm_mis.h"
#include "integrators/photon/density.h"
#include "integrators/photon/photon_mapper.h"
#include "integrators/photon/photon_tracer.h"

namespace tb {

namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Light subpath k of pass i draws from the run's sampler at (seed, kLightPathStream + k, i): with
// sobol or stratified, path k's passes are stratified as a pixel's samples are.
constexpr uint64_t kLightPathStream = uint64_t(3) << 48;
constexpr int kTimedEvery = 8;   // samples per one that is timed (its merges too)
constexpr int64_t kChunk = 1024;  // light paths per task (fixed: the result does not depend on scheduling)

enum class VcmMode { Vcm, Vc, Bpm };

class Vcm final : public Integrator {
public:
    Vcm(const ParamMap& p, VcmMode mode)
        : mode_(mode), emissionKind_(lightPathsFrom(p)), strategies_(p.getBool("strategies")),
          strategiesMax_(p.getInt("strategies_max")) {
        const std::string owner = mode == VcmMode::Bpm ? "bpm" : "vcm";
        if (strategiesMax_ < 2 || strategiesMax_ > 12) throw ParamError(owner + ": strategies_max: expected 2..12");
        if (mode != VcmMode::Bpm) {
            const std::string m = p.getString("mode");
            if (m == "vc") mode_ = VcmMode::Vc;
            else if (m != "vcm") throw ParamError("vcm: mode '" + m + "' (valid: vcm, vc)");
        }
        lightKind_ = lightSamplerFrom(p);
        if (mode != VcmMode::Bpm) {
            vmis_ = p.getBool("vmis");
            const std::string e = p.getString("emission");
            if (e != "footprint" && e != "veach") throw ParamError("vcm: emission '" + e + "' (valid: footprint, veach)");
            footprint_ = e == "footprint";
        }
        const std::string mis = p.getString("mis");
        if (mis == "power") mis_.exponent = 2;
        else if (mis != "balance") throw ParamError(owner + ": mis '" + mis + "' (valid: balance, power)");
        mis_.connect = mode_ != VcmMode::Bpm;
        mis_.nee = mode_ != VcmMode::Bpm || p.getBool("nee");
        if (mode_ != VcmMode::Vc) {
            alpha_ = p.getFloat("alpha");
            if (!(alpha_ > 0 && alpha_ < 1)) throw ParamError(owner + ": alpha must be in (0, 1)");
            initialRadius_ = p.getFloat("initial_radius");
            if (!(initialRadius_ >= 0)) throw ParamError(owner + ": initial_radius must be >= 0");
            try {
                index_ = parsePhotonIndexKind(p.getString("index"));
            } catch (const std::invalid_argument& e) {
                throw ParamError(owner + ": " + e.what());
            }
            if (index_ == PhotonIndexKind::Nanoflann) throw ParamError(owner + ": index 'nanoflann' (valid: grid, flann)");
        }
        if (mode_ == VcmMode::Vcm) {
            try {
                choiceMode_ = MergeChoice::parse(p.getString("merge_choice"));
            } catch (const std::invalid_argument& e) {
                throw ParamError(std::string("vcm: ") + e.what());
            }
        }
        if (mode_ != VcmMode::Vc) {
            const std::string m = p.getString("merge");
            if (m == "first") mis_.firstHitOnly = true;
            else if (m != "all") throw ParamError(owner + ": merge '" + m + "' (valid: all, first)");
            camis_ = p.getBool("camis");
            perPixel_ = p.getInt("light_subpaths");
            if (perPixel_ < 1 || perPixel_ > 16) throw ParamError(owner + ": light_subpaths: expected 1..16");
            // The choice weighs vcm's merging passes against passes bdpt renders with one light subpath per pixel.
            if (perPixel_ > 1 && mode_ == VcmMode::Vcm && choiceMode_ != MergeChoice::Mode::Always)
                throw ParamError("vcm: light_subpaths > 1 needs merge_choice=always");
        }
        if (strategies_) addStrategyLayers();
        // The passes where no pixel merges are bdpt's estimator with the same
        // parts (eta = 0 in every weight): bdpt renders them (strategy images
        // need vcm's own layers, so not with strategies=true).
        if (mode_ == VcmMode::Vcm && choiceMode_ == MergeChoice::Mode::Moments && !strategies_)
            bdpt_ = makeBdptStrategies(methodParams(p, bdptParams()));
    }

    std::vector<std::string> extraLayers() const override { return layers_; }

    std::string name() const override { return mode_ == VcmMode::Bpm ? "bpm" : "vcm"; }

    void prepare(const RenderContext& ctx) override {
        if (ctx.maxBounces + 2 > kMaxPathVertices) throw ParamError(name() + " supports --max-bounces up to 64");
        specular_ = ctx.scene.features().specular() || ctx.forced.specular;
        media_ = !ctx.scene.media().empty();
        pixels_ = int64_t(ctx.camera.width()) * ctx.camera.height();
        paths_ = pixels_ * perPixel_;
        mis_.splatPaths = float(perPixel_);
        r1_ = initialRadius(ctx.scene, initialRadius_);
        // bpm with nee=false has no strategy s = 1, so no light sampler beside
        // the luminaire choice of its light paths (whose estimate uses the
        // tree, as lt's). Where bdpt renders the passes without merges, its light sampler (the
        // same kind: vcm's light_sampler) serves vcm's own passes too, so that
        // its spatial cells are built once (78 ms on scene10 at 96 x 72).
        if (bdpt_) {
            bdpt_->prepare(ctx);
            lights_ = &bdpt_->lightSampler();
        } else {
            ownLights_ = std::make_unique<LightSampler>(ctx.scene, mis_.anyConnection() ? lightKind_ : LightSamplerKind::Tree);
            lights_ = ownLights_.get();
        }
        ownLightPaths_ = std::make_unique<EmissionDistribution>(ctx.scene);
        lightPaths_ = ownLightPaths_.get();
        // Strategy s = 1 gets its own light point whenever its light choice
        // differs from the light subpath's (one-light scenes: never), as in bdpt.
        multipleLights_ = ctx.scene.lightCount() > 1;
        resample_ = mis_.anyConnection() && multipleLights_ &&
                    (lights_->kind() != LightSamplerKind::Power || emissionKind_ != EmissionKind::Power);
        mis_.lights = resample_ ? lights_ : nullptr;
        mis_.emission = lightPaths_;
        if (vmis_) variance_.init(ctx.camera.width(), ctx.camera.height(), ctx.maxBounces + 2);
        choice_.init(choiceMode_, ctx.camera.width(), ctx.camera.height(), vmis_ ? variance_.slots() : 0);
        bdptPasses_ = tracedPasses_ = builtPasses_ = 0;
    }

    uint64_t memoryEstimate(const RenderContext& ctx) const override {
        // Per light path at most --max-bounces + 1 vertices with their D, photon and index entry.
        const uint64_t perVertex = sizeof(PathVertex) + sizeof(float) * (choiceMode_ != MergeChoice::Mode::Always && !mis_.firstHitOnly ? 2 : 1) + sizeof(uint32_t) +
                                   (mode_ == VcmMode::Vc ? 0 : uint64_t(kPhotonBytesEstimate) + sizeof(uint32_t));
        return uint64_t(ctx.camera.width()) * ctx.camera.height() * uint64_t(perPixel_) * uint64_t(ctx.maxBounces + 1) * perVertex +
               // the driver's splat buffer: one t = 1 splat per light vertex and sample (three with strategy images)
               uint64_t(ctx.camera.width()) * ctx.camera.height() * uint64_t(perPixel_) * uint64_t(ctx.maxBounces + 1) * sizeof(Splat) *
                   (strategies_ ? 3 : 1) +
               (footprint_ ? EmissionFootprint::bytesFor(ctx.camera.width(), ctx.camera.height()) : 0) +
               // variance-aware MIS: one moments splat per camera strategy and sample, and its sums (as bdpt)
               (vmis_ ? uint64_t(ctx.camera.width()) * ctx.camera.height() *
                            (uint64_t(ctx.maxBounces + 2) * (ctx.maxBounces + 3) / 2 * sizeof(Splat) + 8) : 0) +
               // merge_choice=moments: per pixel its film sums and its own four, and the stat splats of a sample
               (choiceMode_ == MergeChoice::Mode::Moments
                    ? uint64_t(ctx.camera.width()) * ctx.camera.height() *
                          ((MergeChoice::kPerPixel + 4) * 8 + uint64_t(MergeChoice::kPerPixel + 2 * (ctx.maxBounces + 1)) * sizeof(Splat))
                    : 0);
    }

    std::string effects() const override {
        std::string e = mode_ == VcmMode::Vcm ? "connections+merging"
                        : mode_ == VcmMode::Vc ? "connections"
                        : mis_.nee             ? "merging+next-event"
                                               : "merging";
        e += std::string(" mis(") + (mis_.exponent == 2 ? "power" : "balance") + ")";
        if (mode_ != VcmMode::Vc) {
            char buf[96];
            std::snprintf(buf, sizeof buf, " radius(r1=%.4g,alpha=%.3g) index=%s merge=%s", r1_, alpha_,
                          photonIndexName(index_), mis_.firstHitOnly ? "first" : "all");
            e += buf;
            if (mode_ == VcmMode::Vcm) e += std::string(" merge-choice(") + MergeChoice::name(choiceMode_) + ")";
            if (camis_) e += " correlation-aware-merges";
            if (perPixel_ > 1) e += " light-subpaths(" + std::to_string(perPixel_) + "-per-pixel)";
        }
        e += specular_ ? " specular-paths" : " diffuse-only-paths";
        if (mis_.connect) e += footprint_ ? " emission(footprint)" : " emission(veach)";
        if (vmis_) e += " variance-aware-mis";
        if (strategies_) e += " strategy-images";
        if (media_) e += mode_ == VcmMode::Vc ? " media(medium-vertices)" : " media(medium-vertices, point-point-merges)";
        if (bdpt_) e += " unmerged-passes-by-bdpt";
        // As bdpt (vcm: where s = 1 has its own light point) and lt (bpm: wherever there is a choice).
        if (resample_) e += lights_->effect();
        if (resample_ || (!mis_.anyConnection() && multipleLights_)) e += std::string(" light-paths(") + emissionName(emissionKind_) + ")";
        return e;
    }

    // r_i = r_1 i^((alpha - 1) / 2) for pass i = pass + 1; in media r_v,i = r_1 i^((alpha - 1) / 3),
    // so that the volume kernel's (4/3) pi r_v^3 falls as the surface one's pi r_i^2 does.
    float radiusOfPass(int pass) const { return r1_ * std::pow(float(pass + 1), (alpha_ - 1) / 2); }
    float volumeRadiusOfPass(int pass) const { return r1_ * std::pow(float(pass + 1), (alpha_ - 1) / 3); }

    void beginPass(const RenderContext& ctx, int pass) override {
        // A pass where no pixel merges (before the measured passes, or after a
        // choice of none) is bdpt's: its light subpaths are traced per sample.
        // bdpt sees every pass, so that its emission estimate (pass 0) and
        // footprint table are built.
        if (bdpt_) bdpt_->beginPass(ctx, pass);
        // The emission estimate runs inside the first pass, so its time counts
        // (as bdpt's); where bdpt renders passes, its estimate (the same one) is vcm's.
        if (pass == 0 && emissionKind_ == EmissionKind::Image && ctx.scene.lightCount() > 1) {
            if (bdpt_) {
                lightPaths_ = &bdpt_->lightPaths();
            } else {
                ownLightPaths_ = imageDrivenEmission(ctx, *lights_, kEmissionPaths, kEmissionPowerFloor);
                lightPaths_ = ownLightPaths_.get();
            }
            mis_.emission = lightPaths_;
        }
        delegating_ = bdpt_ && !choice_.collecting() && !choice_.any();
        if (delegating_) {
            ++bdptPasses_;
            return;
        }
        ++tracedPasses_;
        const EmissionDistribution* emission = lightPaths_->kind() == EmissionKind::Power ? nullptr : lightPaths_;
        const auto t0 = Clock::now();
        if (footprint_ && mis_.connect && (tracedPasses_ == 1 || !emission_.builtFor(ctx.camera))) emission_.build(ctx.scene, ctx.camera);
        const int maxVertices = ctx.maxBounces + 2;
        if (mode_ != VcmMode::Vc) {
            // The measured passes' merges reach only the choice's statistics, and
            // they merge at the radius of a late pass (MergeChoice::kHorizon), the one
            // the choice must live with: a merge's variance grows as 1 / r_i^2.
            const int at = choice_.collecting() ? MergeChoice::kHorizon - 1 : pass;
            radius_ = radiusOfPass(at);
            mis_.eta = float(double(paths_) * kPi * double(radius_) * radius_);
            mis_.correlationPaths = camis_ ? float(paths_) : 0.0f;
            if (media_) {
                radiusVolume_ = volumeRadiusOfPass(at);
                mis_.etaVolume = float(double(paths_) * (4.0 / 3.0) * kPi * std::pow(double(radiusVolume_), 3));
            }
        }
        // Light subpaths in chunks, concatenated in chunk order (bit-identical for any thread count).
        const int64_t chunks = (paths_ + kChunk - 1) / kChunk;
        // Light-side sums with eta = 0 for the pixels that do not merge; with
        // merge=first the light side has no merges and D_ serves both.
        const bool keepD0 = choiceMode_ != MergeChoice::Mode::Always && !mis_.firstHitOnly;
        VcmMis mis0 = mis_;
        mis0.eta = 0;
        // Kept across passes, so that a pass reuses the last one's memory
        // (fresh buffers cost page faults: 9% of a mode=vc run, perf, scene1).
        std::vector<Chunk>& out = chunks_;
        out.resize(static_cast<size_t>(chunks));
        for (Chunk& ch : out) ch.v.clear(), ch.D.clear(), ch.D0.clear(), ch.size.clear(), ch.rays = 0;
        tbb::parallel_for(tbb::blocked_range<int64_t>(0, chunks), [&](const tbb::blocked_range<int64_t>& r) {
            Subpath light;
            float D[kMaxPathVertices], D0[kMaxPathVertices];
            for (int64_t c = r.begin(); c != r.end(); ++c) {
                Chunk& ch = out[size_t(c)];
                const uint64_t raysBefore = threadCounters().rays;
                for (int64_t k = c * kChunk; k < std::min(paths_, (c + 1) * kChunk); ++k) {
                    Sampler sampler(ctx.sampler, ctx.seed, kLightPathStream + uint64_t(k), uint64_t(pass), ctx.plannedSamples);
                    lightSubpath(ctx, sampler, maxVertices - 1, specular_, light, emission);
                    // Strategy 1's density for vertex 0, from vertex 1 (for every s >= 2 and merge).
                    if (resample_ && light.size >= 2)
                        light.v[0].pdfS1 = lights_->pdfA(light.v[1].p, light.v[1].ng, light.v[0].prim);
                    subpathMisSums(light, true, mis_, D);
                    ch.v.insert(ch.v.end(), light.v.begin(), light.v.begin() + light.size);
                    ch.D.insert(ch.D.end(), D, D + light.size);
                    if (keepD0) {
                        subpathMisSums(light, true, mis0, D0);
                        ch.D0.insert(ch.D0.end(), D0, D0 + light.size);
                    }
                    ch.size.push_back(uint32_t(light.size));
                }
                ch.rays = threadCounters().rays - raysBefore;
            }
        });
        vertices_.clear();
        D_.clear();
        D0_.clear();
        start_.assign(1, 0);
        for (const Chunk& ch : out) {
            vertices_.insert(vertices_.end(), ch.v.begin(), ch.v.end());
            D_.insert(D_.end(), ch.D.begin(), ch.D.end());
            D0_.insert(D0_.end(), ch.D0.begin(), ch.D0.end());
            for (uint32_t s : ch.size) start_.push_back(start_.back() + s);
            lightRays_ += ch.rays;
        }
        const auto t1 = Clock::now();
        traceSeconds_ += std::chrono::duration<double>(t1 - t0).count();
        if (mode_ == VcmMode::Vc) return;
        map_ = PhotonMap(index_);
        volumeMap_ = PhotonMap(index_);
        mergeVertex_.clear();
        volumeMergeVertex_.clear();
        if (!choice_.any()) return;  // no block merges: no map, no queries (vcm costs what vc costs)
        // The range search over the light vertices a merge can use: after the
        // luminaire, not delta. Vertex j of a subpath has j - 1 events before it.
        // Medium vertices go to a map of their own, searched in 3-D balls.
        std::vector<Photon> photons, volumePhotons;
        std::vector<uint32_t> vertexOf, volumeVertexOf;
        photons.reserve(vertices_.size());
        vertexOf.reserve(vertices_.size());
        for (int64_t k = 0; k < paths_; ++k)
            for (uint32_t i = start_[size_t(k)] + 1; i < start_[size_t(k) + 1]; ++i) {
                const PathVertex& v = vertices_[i];
                if (v.delta) continue;
                const int bounces = int(i - start_[size_t(k)]) - 1;
                if (v.inMedium()) {
                    volumePhotons.push_back(volumePhoton(v.p, -v.wo, v.beta, bounces));
                    volumeVertexOf.push_back(i);
                    continue;
                }
                photons.push_back(surfacePhoton(v.p, v.ng, v.wo, v.beta, bounces));
                vertexOf.push_back(i);
            }
        std::vector<uint32_t> source;
        map_.build(std::move(photons), radius_, &source);
        mergeVertex_.resize(source.size());
        for (size_t i = 0; i < source.size(); ++i) mergeVertex_[i] = vertexOf[source[i]];
        if (!volumePhotons.empty()) {
            volumeMap_.build(std::move(volumePhotons), radiusVolume_, &source);
            volumeMergeVertex_.resize(source.size());
            for (size_t i = 0; i < source.size(); ++i) volumeMergeVertex_[i] = volumeVertexOf[source[i]];
        }
        buildSeconds_ += secondsSince(t1);
        ++builtPasses_;
        stored_ += int64_t(map_.size() + volumeMap_.size());
        volumeStored_ += int64_t(volumeMap_.size());
    }

    float sample(const RenderContext& ctx, int px, int py, Sampler& sampler, SampleSink& sink) const override {
        if (delegating_) return bdpt_->sample(ctx, px, py, sampler, sink);
        thread_local Subpath camera, light, light1, extra;
        thread_local float DC[kMaxPathVertices], DC0[kMaxPathVertices];
        thread_local std::vector<PhotonNeighbor> nb;
        // The sample's time (and its merges') is read in one pixel of every kTimedEvery (the sidecar's estimate).
        const bool timed = (px + py) % kTimedEvery == 0;
        const auto t0 = timed ? Clock::now() : Clock::time_point{};
        const uint64_t raysBefore = threadCounters().rays + threadCounters().shadowRays;
        const int maxVertices = ctx.maxBounces + 2;
        const Vec2 uf = sampler.get2D(dims::kFilm);
        const float cx = float(px) + uf.x, cy = float(py) + uf.y;
        cameraSubpath(ctx, cx, cy, sampler, maxVertices, specular_, camera);
        const bool collect = vmis_ && variance_.collecting();
        // Per-pixel merging (merge_choice.h): a path's weights take eta from the
        // pixel its film point lies in, eta = 0 where that pixel does not merge.
        // misC is this camera pixel's; mis0 is vc's, for the measured F_vc,
        // which is also what a measured pass adds to the image (merge_choice.h).
        const bool measure = choice_.collecting();
        const VcmMis misC = misForPixel(cx, cy);
        VcmMis mis0 = mis_;
        mis0.eta = 0;
        subpathMisSums(camera, false, misC, DC);
        if (measure) subpathMisSums(camera, false, mis0, DC0);
        // This pixel's light subpath.
        const size_t k = size_t(py) * ctx.camera.width() + size_t(px);  // its light subpath (and k + j N, j < light_subpaths)
        const uint32_t b = start_[k];
        light.size = int(start_[k + 1] - b);
        std::copy(vertices_.begin() + b, vertices_.begin() + b + light.size, light.v.begin());
        const float* DL = D_.data() + b;
        const float* DL0 = D0_.empty() ? DL : D0_.data() + b;  // the light side's sums with eta = 0
        float L = 0, Lvc = 0;  // Lvc: F_vc, the connections under vc's weights (measured passes only: the image's)
        int64_t connections = 0, merges = 0, volumeMerges = 0, visited = 0, queries = 0;
        double mergeSeconds = 0;
        for (int t = 1; t <= camera.size; ++t) {
            const PathVertex& pv = camera.v[t - 1];
            if (t >= 2 && !pv.inMedium() && pv.material->isEmissive()) {  // s = 0
                const float value = connectContribution(ctx, light, 0, camera, t);
                if (value > 0) {
                    const bool two = t == 2;
                    const float w = two ? twoVertexMis(ctx, light, 0, camera, float(px) + 0.5f, float(py) + 0.5f)
                                        : connectionWeight(ctx, light, misC.merge() ? DL : DL0, 0, camera, DC, t, cx, cy, misC);
                    if (collect && t >= 3) collectMoments(sink, cx, cy, t, 0, value);
                    L += w * value;
                    if (measure) Lvc += (two ? w : connectionWeight(ctx, light, DL0, 0, camera, DC0, t, cx, cy, mis0)) * value;
                    else addStrategy(sink, layerOf(0, t), w * value, value);
                }
            }
            // bpm: with nee only s = 1, t >= 2 (next-event estimation), else no connection.
            if (!pv.delta)
                for (int s = 1; s <= light.size && s + t <= maxVertices && mis_.connects(s, t); ++s) {
                    if (t == 1) {
                        // Where the footprint model gives the (1, 1) splat weight 0 it is not traced.
                        if (s == 1 && footprint_ && !strategies_ && emission_.cameraOnlyAt(ctx.camera, light.v[0].p)) continue;
                        CameraSplat c = connectToCamera(ctx, light, s, &sampler.rng());
                        if (!(c.value > 0)) continue;
                        if (s >= 2) c.value /= float(perPixel_);  // one of K = light_subpaths x N splats (We has 1 / N)
                        // The landing pixel's flag: its camera paths would (or would not) merge this path.
                        const VcmMis misL = misForPixel(c.x, c.y);
                        const float w = s == 1 ? twoVertexMis(ctx, light, 1, camera, c.x, c.y)
                                               : connectionWeight(ctx, light, misL.merge() ? DL : DL0, s, camera, DC, 1, c.x, c.y, misL);
                        if (measure) {
                            const float w0 = s == 1 ? w : connectionWeight(ctx, light, DL0, s, camera, DC0, 1, c.x, c.y, mis0);
                            sink.splat(0, c.x, c.y, w0 * c.value);
                            sink.stat(choice_.slot(c.x, c.y, MergeChoice::kSplatVcm), w * c.value);
                            sink.stat(choice_.slot(c.x, c.y, MergeChoice::kSplatVc), w0 * c.value);
                            continue;
                        }
                        sink.splat(0, c.x, c.y, w * c.value);
                        splatStrategy(sink, layerOf(s, 1), c, w);
                    } else {
                        const Subpath* lightPath = &light;
                        if (resample_ && s == 1) {
                            // s = 1 with its own light point, chosen by the light sampler at camera vertex t - 1
                            // (bounce t - 2: its next-event slots), as in bdpt.
                            const float uL = sampler.get1D(dims::camera(t - 2, dims::kLightChoice));
                            const Vec2 u = sampler.get2D(dims::camera(t - 2, dims::kLightPoint));
                            const LightPoint lp = lights_->sampleLightPoint(pv.p, pv.ng, uL, u);
                            if (!(lp.pdfA > 0)) continue;
                            lightVertexFromSampler(ctx, lp, lightPaths_->pdfA(lp.prim), light1);
                            lightPath = &light1;
                        }
                        const float value = connectContribution(ctx, *lightPath, s, camera, t, &sampler.rng());
                        if (!(value > 0)) continue;
                        const float w = connectionWeight(ctx, *lightPath, misC.merge() ? DL : DL0, s, camera, DC, t, cx, cy, misC);
                        if (collect && s + t >= 3) collectMoments(sink, cx, cy, s + t, s, value);
                        L += w * value;
                        if (measure) Lvc += connectionWeight(ctx, *lightPath, DL0, s, camera, DC0, t, cx, cy, mis0) * value;
                        else addStrategy(sink, layerOf(s, t), w * value, value);
                    }
                    ++connections;
                }
            // Merges at camera vertex j = t - 1 >= 1 with light vertices i, i + j + 1 <= maxVertices
            // (none where this pixel does not merge: misC.eta = 0).
            if (t + 1 <= maxVertices && cameraMergeStrategy(camera, t - 1, misC)) {
                const auto m0 = timed ? Clock::now() : Clock::time_point{};
                // A medium vertex merges with the light's medium vertices within r_v (a 3-D ball).
                const bool volume = pv.inMedium();
                const PhotonMap& map = volume ? volumeMap_ : map_;
                const float r = volume ? radiusVolume_ : radius_;
                photonsWithinRadius(map, pv.p, r * r, nb);
                ++queries;
                visited += int64_t(nb.size());
                // Light vertex j (j - 1 events before it) at camera vertex t - 1: a path of j + t <= maxVertices vertices.
                const PhotonQuery query{pv.p, dot(pv.ng, pv.wo) >= 0 ? pv.ng : -pv.ng, maxVertices - t - 1, false};
                float sum = 0;
                float byLength[2][kMaxPathVertices + 1];  // strategy images: weighted and unweighted merges by path length
                if (strategies_) std::fill(&byLength[0][0], &byLength[0][0] + 2 * (kMaxPathVertices + 1), 0.0f);
                for (const PhotonNeighbor& q : nb) {
                    const Photon& ph = map.photons()[q.index];
                    if (volume ? int(ph.bounces) > query.maxBounces : !photonAccepted(ph, query)) continue;
                    const uint32_t i = (volume ? volumeMergeVertex_ : mergeVertex_)[q.index];
                    const PathVertex& lv = vertices_[i];
                    const float f = volume ? phaseEval(pv.medium->g(), pv.wo, lv.wo)
                                           : bsdfEval(*pv.material, pv.ng, pv.wo, lv.wo, TransportMode::Radiance);
                    if (!(f > 0)) continue;
                    const int j = int(ph.bounces) + 1;  // lv's index in its subpath
                    const int n = j + t;
                    const float* scale = vmis_ ? variance_.scales(cx, cy, n) : nullptr;
                    float w;
                    if (scale || misC.correlated()) {
                        thread_local PathDensities dens;
                        mergeDensities(ctx, &vertices_[i - j], j, camera, t - 1, dens);
                        w = explicitMisWeight(dens, true, j, misC, scale);
                    } else {
                        w = mergeMisWeight(vertices_[i - 1], lv, D_[i - 1], camera.v[t - 2], pv, DC[t - 2], ctx, misC);
                    }
                    sum += w * f * lv.beta;
                    ++merges;
                    volumeMerges += volume;
                    if (strategies_) {
                        byLength[0][n] += w * f * lv.beta;
                        byLength[1][n] += f * lv.beta;
                    }
                }
                // eta = N pi r^2: the box kernel over N light paths. In a medium eta = N (4/3) pi r_v^3, and
                // sigma_s at the merged vertex is in the light vertex's beta already: the camera's is divided out.
                const float beta = volume ? pv.beta / (pv.medium->albedo() * pv.sigmaT) : pv.beta;
                const float eta = volume ? mis_.etaVolume : mis_.eta;
                L += beta * sum / eta;
                if (strategies_ && !measure)  // the merge of light vertex k with camera vertex t - 1: path of n = k + t vertices
                    for (int n = t + 1; n <= std::min(maxVertices, strategiesMax_); ++n)
                        addStrategy(sink, mergeLayer_[n][t], beta * byLength[0][n] / eta, beta * byLength[1][n] / eta);
                if (timed) mergeSeconds += kTimedEvery * secondsSince(m0);
            }
        }
        // light_subpaths = m > 1: the pass's light subpaths k + j N (j = 1 .. m - 1) splat
        // to the camera here too (t = 1, s >= 2; the (1, 1) splat stays subpath k's, so the
        // two-vertex weights keep one light subpath per pixel), each as one of K = m N.
        if (perPixel_ > 1 && mis_.connects(2, 1))
            for (int j = 1; j < perPixel_; ++j) {
                const size_t kj = k + size_t(j) * size_t(pixels_);
                const uint32_t bj = start_[kj];
                extra.size = int(start_[kj + 1] - bj);
                std::copy(vertices_.begin() + bj, vertices_.begin() + bj + extra.size, extra.v.begin());
                for (int s = 2; s <= extra.size && s + 1 <= maxVertices; ++s) {
                    CameraSplat c = connectToCamera(ctx, extra, s, &sampler.rng());
                    if (!(c.value > 0)) continue;
                    c.value /= float(perPixel_);
                    const float w = connectionWeight(ctx, extra, D_.data() + bj, s, camera, DC, 1, c.x, c.y, misForPixel(c.x, c.y));
                    sink.splat(0, c.x, c.y, w * c.value);
                    splatStrategy(sink, layerOf(s, 1), c, w);
                    ++connections;
                }
            }
        if (measure) {  // F_vcm, F_vc and the counted cost of this sample (merge_choice.h)
            sink.stat(choice_.slot(cx, cy, MergeChoice::kCamVcm), L);
            sink.stat(choice_.slot(cx, cy, MergeChoice::kCamVc), Lvc);
            sink.stat(choice_.slot(cx, cy, MergeChoice::kRays),
                      float(threadCounters().rays + threadCounters().shadowRays - raysBefore));
            sink.stat(choice_.slot(cx, cy, MergeChoice::kQueries), float(queries));
            sink.stat(choice_.slot(cx, cy, MergeChoice::kPhotons), float(visited));
        }
        Tally& tally = tally_.local();
        tally.connections += connections;
        tally.merges += merges;
        tally.volumeMerges += volumeMerges;
        if (timed) {
            tally.mergeNs += int64_t(mergeSeconds * 1e9);
            tally.sampleNs += int64_t(kTimedEvery * secondsSince(t0) * 1e9);
        }
        return measure ? Lvc : L;
    }

    // The MIS of paths whose film point is raster (x, y): eta = 0 where that pixel does not merge.
    VcmMis misForPixel(float x, float y) const {
        VcmMis m = mis_;
        if (mode_ == VcmMode::Vcm && !choice_.merges(x, y)) m.eta = 0;
        return m;
    }

    // Weight of connection (s, t) for the camera sample at raster (x, y): the
    // recursion, or with variance-aware scales for this length (or camis) the explicit form.
    float connectionWeight(const RenderContext& ctx, const Subpath& light, const float* DL, int s, const Subpath& camera,
                           const float* DC, int t, float x, float y, const VcmMis& mis) const {
        const float* scale = vmis_ ? variance_.scales(x, y, s + t) : nullptr;
        if (!scale && !mis.correlated()) return connectionMisWeight(ctx, light, DL, s, camera, DC, t, mis);
        thread_local PathDensities dens;
        connectionDensities(ctx, light, s, camera, t, dens);
        vertex0Densities(light, s, camera, t, mis, dens);
        return explicitMisWeight(dens, false, s, mis, scale);
    }
    void collectMoments(SampleSink& sink, float x, float y, int n, int s, float value) const {
        const int64_t k = variance_.slot(x, y, n, s, 0);
        if (k >= 0) sink.statMoments(uint32_t(k), value);
    }
    // The film's statistics: variance_mis's slots, then merge_choice's.
    size_t statSlots(const RenderContext&) const override { return (vmis_ ? variance_.slots() : 0) + choice_.slots(); }
    void endPass(const RenderContext& ctx, const std::vector<double>& stats, int64_t passesDone) override {
        if (vmis_) variance_.update(stats, passesDone);
        // bdpt's scales from the same film statistics (its slots are vmis's, first), so they stay vcm's.
        if (bdpt_) bdpt_->endPass(ctx, stats, passesDone);
        // Per pass that traced light subpaths, and per pass that built a map.
        choice_.update(stats, passesDone, double(lightRays_) / (double(paths_) * double(std::max<int64_t>(tracedPasses_, 1))),
                       double(stored_) / double(std::max<int64_t>(builtPasses_, 1)));
    }

    // Two-vertex paths (directly seen emission) have no merges: bdpt's
    // footprint weights (emission_mis.h) or, with emission=veach, the heuristic.
    float twoVertexMis(const RenderContext& ctx, const Subpath& light, int s, const Subpath& camera, float x, float y) const {
        if (!mis_.connect) return 1;  // bpm: the camera ray is the only strategy
        thread_local PathDensities dens;
        connectionDensities(ctx, light, s, camera, 2 - s, dens);
        vertex0Densities(light, s, camera, 2 - s, mis_, dens);  // s = 0: the emission density of x_0
        if (!footprint_) return twoVertexWeight(dens, s, EmissionMode::Veach, mis_.exponent, 1);
        return twoVertexWeight(dens, s, EmissionMode::Footprint, mis_.exponent, emission_.kappa(x, y));
    }

    void reportStats(IntegratorStats& st) const override {
        if (footprint_ && mis_.connect) emission_.report(st);
        if (lights_ && mis_.anyConnection()) reportLightSampler(*lights_, st);
        if (lightPaths_) reportLightPaths(*lightPaths_, st);
        if (vmis_) {
            st.numbers["vmis_passes_measured"] = double(variance_.passesUsed());
            st.numbers["vmis_blocks_adapted"] = variance_.blocksAdapted();
        }
        if (bdpt_) st.numbers["passes_by_bdpt"] = double(bdptPasses_);  // no pixel merging: bdpt's estimator and code
        st.numbers["light_paths_per_pass"] = double(paths_);
        st.numbers["light_vertices_traced"] = double(vertices_.size());  // the last pass
        st.numbers["light_path_rays"] = double(lightRays_);  // beside the driver's camera and shadow rays
        const Tally all = tallies();
        st.numbers["connections"] = double(all.connections);
        st.numbers["seconds_light_paths"] = traceSeconds_;
        const double sampleS = double(all.sampleNs) * 1e-9, mergeS = double(all.mergeNs) * 1e-9;
        st.numbers["seconds_camera_paths_and_connections"] = sampleS - mergeS;  // summed over threads
        if (mode_ == VcmMode::Vc) return;
        st.numbers["radius_initial"] = r1_;
        st.numbers["radius_alpha"] = alpha_;
        st.numbers["radius_final"] = radius_;
        if (media_) {
            st.numbers["radius_volume_final"] = radiusVolume_;
            st.numbers["merges_in_volume"] = double(all.volumeMerges);  // of "merges"
            st.numbers["light_vertices_stored_in_volume"] = double(volumeStored_);
            st.text["radius_volume_schedule"] = "r_v,i = r_1 i^((alpha - 1) / 3)";
        }
        st.numbers["light_vertices_stored"] = double(stored_);  // over all passes
        st.numbers["merges"] = double(all.merges);
        st.numbers["seconds_build"] = buildSeconds_;
        st.numbers["seconds_merging"] = mergeS;  // summed over threads
        st.text["index"] = photonIndexName(index_);
        if (mode_ == VcmMode::Vcm) {
            st.text["merge_choice"] = MergeChoice::name(choiceMode_);
            st.numbers["merge_choice_blocks"] = choice_.blocks();
            st.numbers["merge_choice_blocks_merging"] = choice_.blocksMerging();
            st.numbers["merge_choice_passes_measured"] = double(choice_.passesUsed());
            st.numbers["merge_choice_blocks_x"] = choice_.blocksX();
            st.text["merge_choice_map"] = choice_.map();  // row by row, '1': the block merges
            // The predicted gain of the blocks' choice, and of each fold's on the other fold (all three > 1: it merges).
            st.numbers["merge_choice_gain"] = choice_.gain();
            st.numbers["merge_choice_cross_gain_first"] = choice_.crossGain(0);
            st.numbers["merge_choice_cross_gain_second"] = choice_.crossGain(1);
        }
        st.text["radius_schedule"] = "r_i = r_1 i^((alpha - 1) / 2)";
    }

private:
    static constexpr int kEmissionPaths = 16384;  // bdpt's estimate
    static constexpr float kEmissionPowerFloor = 0.1f;

    // Strategy images (Veach's fig. 10.3, with merges): NAME.s1_t2_w.exr
    // (weighted) and _u (unweighted) per connection (s, t) as in bdpt, and
    // NAME.m3_t2_w.exr / _u per merge of light vertex s - 1 with camera
    // vertex t - 1 (a path of s + t - 1 vertices), for paths up to strategies_max vertices.
    void addStrategyLayers() {
        auto add = [this](const std::string& id) {
            const int index = static_cast<int>(layers_.size()) + 1;
            layers_.push_back(id + "_w");
            layers_.push_back(id + "_u");
            return index;
        };
        for (int n = 2; n <= strategiesMax_; ++n) {
            for (int s = 0; s < n; ++s)
                if (s == 0 || mis_.connects(s, n - s)) {
                    std::string id = "s";  // appended piecewise (GCC 12's false -Wrestrict, bug 105329)
                    id += std::to_string(s);
                    id += "_t";
                    id += std::to_string(n - s);
                    connectionLayer_[n][s] = add(id);
                }
            if (mode_ != VcmMode::Vc)
                for (int t = 2; t <= n - 1; ++t) {  // light vertex n - t >= 1, camera vertex t - 1 >= 1
                    std::string id = "m";
                    id += std::to_string(n - t + 1);
                    id += "_t";
                    id += std::to_string(t);
                    mergeLayer_[n][t] = add(id);
                }
        }
    }
    int layerOf(int s, int t) const { return strategies_ && s + t <= strategiesMax_ ? connectionLayer_[s + t][s] : 0; }
    static void addStrategy(SampleSink& sink, int layer, float weighted, float unweighted) {
        if (layer == 0) return;
        sink.addPixel(layer, weighted);
        sink.addPixel(layer + 1, unweighted);
    }
    // A splat to the camera (t = 1) in its strategy's weighted and unweighted layers.
    static void splatStrategy(SampleSink& sink, int layer, const CameraSplat& c, float w) {
        if (layer == 0) return;
        sink.splat(layer, c.x, c.y, w * c.value);
        sink.splat(layer + 1, c.x, c.y, c.value);
    }

    VcmMode mode_;
    LightSamplerKind lightKind_ = LightSamplerKind::Power;  // light_sampler (bpm with nee=false: not used)
    EmissionKind emissionKind_;
    std::unique_ptr<LightSampler> ownLights_;
    const LightSampler* lights_ = nullptr;                 // s = 1's (bpm with nee=false: the estimate's): own or bdpt_'s
    std::unique_ptr<EmissionDistribution> ownLightPaths_;
    const EmissionDistribution* lightPaths_ = nullptr;     // the light subpaths' luminaire choice (own or bdpt_'s)
    bool multipleLights_ = false, resample_ = false;
    bool footprint_ = false;
    EmissionFootprint emission_;
    bool vmis_ = false;
    bool camis_ = false;  // correlation-aware merges (VcmMis::correlationPaths)
    int perPixel_ = 1;    // light subpaths per pixel and pass (light_subpaths)
    int64_t pixels_ = 0;
    VarianceMis variance_;
    MergeChoice::Mode choiceMode_ = MergeChoice::Mode::Always;  // bpm and mode=vc; vcm reads merge_choice
    MergeChoice choice_;
    bool strategies_;
    int strategiesMax_;
    std::vector<std::string> layers_;
    int connectionLayer_[13][13] = {}, mergeLayer_[13][13] = {};
    VcmMis mis_;
    // vcm (merge_choice=moments): bdpt with vcm's parts, for the passes where no pixel merges.
    std::unique_ptr<BdptStrategies> bdpt_;
    bool delegating_ = false;  // the pass under way is bdpt's
    int64_t bdptPasses_ = 0, tracedPasses_ = 0, builtPasses_ = 0;
    float alpha_ = 0, initialRadius_ = 0, r1_ = 0, radius_ = 0;  // alpha_, initialRadius_, index_: the ParamSpecs'
    PhotonIndexKind index_{};
    bool specular_ = true;
    int64_t paths_ = 0;
    // The pass's light subpaths: path k's vertices are vertices_[start_[k] .. start_[k + 1]), D_ beside them.
    // One task's light subpaths (kChunk of them) before they are concatenated in chunk order.
    struct Chunk {
        std::vector<PathVertex> v;
        std::vector<float> D, D0;
        std::vector<uint32_t> size;
        uint64_t rays = 0;
    };
    std::vector<Chunk> chunks_;
    std::vector<PathVertex> vertices_;
    std::vector<float> D_, D0_;  // D0_: the sums with eta = 0 (merge=all with a merge choice; else empty)
    std::vector<uint32_t> start_;
    PhotonMap map_, volumeMap_;          // surface and medium light vertices
    std::vector<uint32_t> mergeVertex_, volumeMergeVertex_;  // map photon -> index in vertices_
    bool media_ = false;
    float radiusVolume_ = 0;
    double traceSeconds_ = 0, buildSeconds_ = 0;
    int64_t stored_ = 0;
    uint64_t lightRays_ = 0;
    // The sidecar's counts, per thread (a shared counter's cache line, bounced
    // between cores on every sample, was 2.7% of a merging pass, perf, scene5).
    struct Tally {
        int64_t connections = 0, merges = 0, volumeMerges = 0, mergeNs = 0, sampleNs = 0;
    };
    mutable tbb::enumerable_thread_specific<Tally> tally_;
    Tally tallies() const {
        Tally t;
        for (const Tally& x : tally_) {
            t.connections += x.connections, t.merges += x.merges, t.volumeMerges += x.volumeMerges;
            t.mergeNs += x.mergeNs, t.sampleNs += x.sampleNs;
        }
        return t;
    }
    int64_t volumeStored_ = 0;
};

std::vector<ParamSpec> mergingParams() {
    return {{"alpha", "0.75", "radius schedule r_i = r_1 i^((alpha - 1) / 2); in (0, 1)"},
            photonInitialRadiusParam(),
            photonIndexParam("grid"),
            {"merge", "first", "merge at the camera path's first non-delta vertex only (first: the visible point) or at every one (all)"},
            {"light_subpaths", "1", "light subpaths per pixel and pass, m: K = m N of them merged and splatted to the camera (t = 1, s >= 2; the MIS counts them), connections with one; m > 1 needs merge_choice=always in vcm"},
            {"camis", "false", "correlation-aware merges (Grittmann et al. 2021): a merge behind the visible point counts c N light paths, c from the path's densities and the kernel's area (explicit O(n) weights)"},
            {"strategies", "false", "also write weighted and unweighted images of every connection (s, t) and merge (m)"},
            {"strategies_max", "5", "longest path, in vertices, with strategy images"}};
}

}  // namespace

std::vector<ParamSpec> vcmParams() {
    std::vector<ParamSpec> p = {{"mode", "vcm", "vcm (connections and merging) or vc (connections only)"},
                                {"mis", "balance", "MIS heuristic: balance or power (beta = 2)"},
                                lightSamplerParam(),
                                lightPathsParam(),
                                {"emission", "footprint", "directly seen emission (two-vertex paths): footprint or veach, as in bdpt"},
                                {"vmis", "true", "variance-aware MIS as in bdpt: connections' densities scaled by m2 / (m2 - mu^2), measured (explicit O(n) weights)"},
                                {"merge_choice", "moments", "where to merge: moments (per 16x16 block, iff relative variance x counted cost beats vc's, measured in passes 8-15; passes without merges rendered by bdpt), always, or checker (a fixed checkerboard of blocks: a test of the per-pixel MIS)"}};
    for (auto& s : mergingParams()) p.push_back(s);
    return p;
}
std::unique_ptr<Integrator> makeVcm(const ParamMap& params) { return std::make_unique<Vcm>(params, VcmMode::Vcm); }

std::vector<ParamSpec> bpmParams() {
    std::vector<ParamSpec> p = {{"mis", "balance", "MIS heuristic: balance or power (beta = 2)"},
                                {"nee", "true", "next-event estimation: strategy s = 1 at every camera vertex (t >= 2), a luminaire point by the light sampler, weighed against the merges and s = 0 (false: merges and s = 0 alone)"},
                                lightSamplerParam(),
                                lightPathsParam()};
    for (auto& s : mergingParams()) p.push_back(s);
    return p;
}
std::unique_ptr<Integrator> makeBpm(const ParamMap& params) { return std::make_unique<Vcm>(params, VcmMode::Bpm); }

}  // namespace tb
