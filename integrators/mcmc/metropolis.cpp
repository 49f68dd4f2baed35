#include "integrators/mcmc/metropolis.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/render/film.h"
#include "core/scene/bsdf.h"

namespace tb {

std::vector<ParamSpec> metropolisParams() {
    return {{"large_step", "0.6", "probability of a large step (a fresh uniform vector) per mutation"},
            {"chains", "1024", "Markov chains (a multiple of groups), started by resampling the bootstrap"},
            {"bootstrap", "1", "bootstrap vectors per pixel in each group (film positions stratified by pixel): b = E[I] and the chains' starts"},
            {"mutations", "4", "mutations per pixel per pass, over all chains"},
            {"small_step", "0.0625", "s2 of Kelemen's exponential perturbation (s1 = s2 / 16)"},
            {"groups", "8", "independent groups of chains, each with its own bootstrap and b (their spread is the error)"},
            {"group_images", "false", "also write each group's own estimate as a layer NAME.group<k>.exr"}};
}

MetropolisParams metropolisFrom(const ParamMap& p) {
    MetropolisParams m;
    m.largeStep = p.getFloat("large_step");
    m.chains = p.getInt("chains");
    m.bootstrap = p.getInt("bootstrap");
    m.mutations = p.getFloat("mutations");
    m.smallStep = p.getFloat("small_step");
    m.groups = p.getInt("groups");
    m.groupImages = p.getBool("group_images");
    if (!(m.largeStep >= 0 && m.largeStep <= 1)) throw ParamError("parameter 'large_step': expected a probability in [0, 1]");
    if (m.groups < 1 || m.groups > 64) throw ParamError("parameter 'groups': expected 1..64");
    if (m.chains < 1 || m.chains % m.groups != 0)
        throw ParamError("parameter 'chains': expected a positive multiple of groups (" + std::to_string(m.groups) + ")");
    if (m.bootstrap < 1 || m.bootstrap > 4096) throw ParamError("parameter 'bootstrap': expected 1..4096 vectors per pixel");
    if (!(m.mutations > 0)) throw ParamError("parameter 'mutations': expected > 0");
    if (!(m.smallStep > 0 && m.smallStep <= 0.5f)) throw ParamError("parameter 'small_step': expected in (0, 0.5]");
    return m;
}

float acceptance(float Ix, float Iy) {
    if (!(Ix > 0)) return 1;
    return std::min(1.0f, Iy / Ix);
}

SplatWeights splatWeights(float Ix, float Iy, float a) {
    SplatWeights w;
    if (Ix > 0) w.current = (1 - a) / Ix;
    if (Iy > 0) w.proposal = a / Iy;
    return w;
}

std::vector<std::string> MarkovChainIntegrator::extraLayers() const {
    std::vector<std::string> l;
    if (params_.groupImages)
        for (int g = 0; g < params_.groups; ++g) l.push_back("group" + std::to_string(g));
    return l;
}

void MarkovChainIntegrator::prepare(const RenderContext& ctx) {
    prepareMethod(ctx);
    depths_ = depthCount(ctx);
    seed_ = ctx.seed;
    if (params_.chains / params_.groups < depths_)
        throw ParamError(name() + ": parameter 'chains': expected at least " + std::to_string(depths_) +
                         " per group (one per path length), got " + std::to_string(params_.chains / params_.groups));
    width_ = ctx.camera.width(), height_ = ctx.camera.height();
    const double pixels = double(width_) * height_;
    perChainPerPass_ = std::max<int64_t>(1, std::llround(params_.mutations * pixels / params_.chains));
    perGroupBootstrap_ = params_.bootstrap * int64_t(width_) * height_;
    chains_.clear();
    directApart_ = directEmissionApart();
    directSum_.assign(directApart_ ? size_t(params_.groups) : 0, std::vector<double>(size_t(width_) * height_, 0.0));
    directPasses_.assign(size_t(params_.groups), 0);
    passes_ = iterations_ = accepted_ = largeSteps_ = largeAccepted_ = startMismatches_ = zeroGroups_ = 0;
    counters_ = {};
}

PrimarySamples MarkovChainIntegrator::freshSamples(const RenderContext& ctx, uint64_t stream) const {
    PrimarySamples x(ctx.seed, stream, params_.smallStep);
    return x;
}

// Bootstrap vector i (of group i / n): one large step with its film
// position in the pixel the stratification gives it. Each group's vectors
// visit every pixel `bootstrap` times, in a permuted order per round, so b
// does not miss a few bright pixels (a luminaire seen directly).
size_t MarkovChainIntegrator::bootstrapPixel(int64_t i) const {
    const int64_t pixels = int64_t(width_) * height_;
    const int64_t round = i / pixels;  // rounds of all groups in turn
    return lowdisc::permute(uint32_t(i % pixels), uint32_t(pixels), uint32_t(mix64(mix64(seed_) ^ uint64_t(round))));
}

void MarkovChainIntegrator::startBootstrap(PrimarySamples& x, int64_t i) const {
    const uint32_t p = uint32_t(bootstrapPixel(i));
    x.startIteration(true);
    x.placeFilm(int(p % uint32_t(width_)), int(p / uint32_t(width_)), width_, height_);
}

void MarkovChainIntegrator::bootstrap(const RenderContext& ctx) {
    const auto start = std::chrono::steady_clock::now();
    const int G = params_.groups, D = depths_;
    const int64_t n = perGroupBootstrap_, total = n * G;
    // I of bootstrap vector i at depth d: its own stream i D + d, one large step.
    std::vector<float> w(size_t(total) * D);
    tbb::parallel_for(tbb::blocked_range<int64_t>(0, total, 256), [&](const tbb::blocked_range<int64_t>& r) {
        for (int64_t i = r.begin(); i < r.end(); ++i)
            for (int d = 0; d < D; ++d) {
                PrimarySamples x = freshSamples(ctx, uint64_t(i * D + d));
                startBootstrap(x, i);
                const float f = path(ctx, x, d).f;
                w[size_t(i * D + d)] = std::isfinite(f) && f > 0 ? f : 0.0f;
            }
    });
    // Per group and depth: b_gd, the cdf of its vectors, and its chains. A
    // group's chains are shared among depths in proportion to b_gd (largest
    // remainder, at least one for every depth that carries light), and the
    // chains of one depth estimate that depth's image alone (scale below), so
    // the share need not be exact. pbrt-v3 instead resamples the depth with the
    // start and scales all chains by one b, which holds for b f / I splats only.
    const int C = params_.chains, perGroup = C / G;
    bootMean_.assign(size_t(G * D), 0.0), lSum_.assign(size_t(G * D), 0.0), lCount_.assign(size_t(G * D), 0.0);
    iterationsAt_.assign(size_t(G * D), 0);
    splats_.assign(size_t(G * D), std::vector<double>(size_t(width_) * height_, 0.0));
    std::vector<double> bGroup(size_t(G), 0.0);
    double s1 = 0, s2 = 0;
    std::vector<std::vector<double>> cdf(static_cast<size_t>(G * D));
    std::vector<int> firstChain(size_t(G * D + 1), 0), chainsAt(size_t(G * D), 0);
    for (int g = 0; g < G; ++g) {
        std::vector<double> bd(size_t(D), 0.0);
        for (int d = 0; d < D; ++d) {
            auto& c = cdf[size_t(g * D + d)];
            c.resize(size_t(n));
            double acc = 0;
            for (int64_t i = g * n; i < (g + 1) * n; ++i) c[size_t(i - g * n)] = acc += w[size_t(i * D + d)];
            bd[size_t(d)] = acc / double(n);
            bootMean_[size_t(g * D + d)] = acc / double(n);
            bGroup[size_t(g)] += bd[size_t(d)];
        }
        for (int64_t i = g * n; i < (g + 1) * n; ++i) {
            double Ii = 0;
            for (int d = 0; d < D; ++d) Ii += w[size_t(i * D + d)];
            s1 += Ii, s2 += Ii * Ii;
        }
        int given = 0;
        std::vector<double> remainder(size_t(D), -1.0);
        for (int d = 0; d < D; ++d)
            if (bd[size_t(d)] > 0) {
                const double share = double(perGroup) * bd[size_t(d)] / bGroup[size_t(g)];
                const int k = std::max(1, int(share));
                chainsAt[size_t(g * D + d)] = k, given += k;
                remainder[size_t(d)] = share - k;
            }
        while (given > perGroup) {  // the floor of one chain per depth overdrew: take from the largest
            const int d = int(std::max_element(chainsAt.begin() + g * D, chainsAt.begin() + (g + 1) * D) - (chainsAt.begin() + g * D));
            --chainsAt[size_t(g * D + d)], --given;
        }
        while (given < perGroup && bGroup[size_t(g)] > 0) {
            const int d = int(std::max_element(remainder.begin(), remainder.end()) - remainder.begin());
            ++chainsAt[size_t(g * D + d)], ++given;
            remainder[size_t(d)] -= 1;
        }
    }
    for (int k = 0; k < G * D; ++k) firstChain[size_t(k + 1)] = firstChain[size_t(k)] + chainsAt[size_t(k)];
    bBootstrap_ = s1 / double(total);

    // Chain starts: vector i of the chain's group and depth with probability I_i / sum I.
    chains_.clear();
    chains_.reserve(size_t(C));
    for (int c = 0; c < C; ++c) chains_.push_back({freshSamples(ctx, 0), {}, 0, 0, false});
    std::vector<int64_t> mismatches(size_t(C), 0);
    tbb::parallel_for(tbb::blocked_range<int>(0, C, 8), [&](const tbb::blocked_range<int>& r) {
        for (int c = r.begin(); c < r.end(); ++c) {
            const int gd = int(std::upper_bound(firstChain.begin(), firstChain.end(), c) - firstChain.begin()) - 1;
            if (gd >= G * D) continue;  // a group without light: no chains
            const int g = gd / D, d = gd % D;
            const auto& cdfGD = cdf[size_t(gd)];
            Rng rng(ctx.seed, 0x5ca1ab1eull, uint64_t(c));
            const double u = double(rng.next64() >> 11) * 0x1p-53 * cdfGD.back();
            const int64_t i = g * n + std::min<int64_t>(int64_t(std::upper_bound(cdfGD.begin(), cdfGD.end(), u) - cdfGD.begin()),
                                                        n - 1);
            const int64_t stream = i * D + d;
            Chain& ch = chains_[size_t(c)];
            ch.depth = d;
            ch.group = g;
            ch.x = freshSamples(ctx, uint64_t(stream));
            startBootstrap(ch.x, i);
            ch.current = path(ctx, ch.x, ch.depth);  // the bootstrap's path again
            ch.x.accept();
            if (ch.current.f != w[size_t(stream)]) ++mismatches[size_t(c)];
            ch.x.reseed(ctx.seed, 0x100000000ull + uint64_t(c));
            ch.live = ch.current.f > 0;
        }
    });
    for (int64_t m : mismatches) startMismatches_ += m;
    zeroGroups_ = 0;
    for (int g = 0; g < G; ++g) zeroGroups_ += !(bGroup[size_t(g)] > 0);
    bootstrapSeconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void MarkovChainIntegrator::beginPass(const RenderContext& ctx, int pass) {
    beginMethodPass(ctx, pass);
    if (pass == 0) bootstrap(ctx);  // inside the first pass, so that its time counts
    currentPass_ = pass;
    if (directApart_) ++directPasses_[size_t(pass % params_.groups)];
    const int C = params_.chains, GD = params_.groups * depths_;
    constexpr int kChunk = 4;
    const int chunks = (C + kChunk - 1) / kChunk;
    struct ChunkOut {
        std::vector<Splat> splats;  // layer: the chain's (group, depth)
        std::vector<double> bSum, bCount;
        std::array<int64_t, 4> n{};  // iterations, accepted, large, large accepted
        Counters counters;
    };
    std::vector<ChunkOut> outs(static_cast<size_t>(chunks));
    tbb::parallel_for(tbb::blocked_range<int>(0, chunks, 1), [&](const tbb::blocked_range<int>& r) {
        for (int k = r.begin(); k < r.end(); ++k) {
            const Counters before = threadCounters();
            ChunkOut& out = outs[size_t(k)];
            out.splats.reserve(size_t(kChunk * perChainPerPass_ * 2));
            out.bSum.assign(size_t(GD), 0.0), out.bCount.assign(size_t(GD), 0.0);
            for (int c = k * kChunk; c < std::min(C, (k + 1) * kChunk); ++c) {
                Chain& ch = chains_[size_t(c)];
                if (!ch.live) continue;
                const int gd = ch.group * depths_ + ch.depth;
                auto pathFn = [&](PrimarySamples& x) {
                    PathSample p = path(ctx, x, ch.depth);
                    // Caught where born: a NaN would be accepted, an Inf trap the chain, a negative bias the weights.
                    if (!(std::isfinite(p.f) && p.f >= 0)) {
                        ++threadCounters().invalidSamples;
                        p.f = 0;
                    }
                    return p;
                };
                auto splatFn = [&](const PathSample& p, float weight) {
                    const int px = std::clamp(int(p.x), 0, width_ - 1), py = std::clamp(int(p.y), 0, height_ - 1);
                    out.splats.push_back({uint32_t(gd), uint32_t(py * width_ + px), weight * p.f});
                };
                for (int64_t m = 0; m < perChainPerPass_; ++m) {
                    const StepResult s = metropolisStep(ch.x, ch.current, params_.largeStep, pathFn, splatFn);
                    ++out.n[0], out.n[1] += s.accepted;
                    if (s.large) {
                        ++out.n[2], out.n[3] += s.accepted;
                        out.bSum[size_t(gd)] += s.proposalI, out.bCount[size_t(gd)] += 1;
                    }
                }
            }
            out.counters += threadCounters() - before;
        }
    });
    for (const ChunkOut& out : outs) {  // chunk order: deterministic
        for (const Splat& s : out.splats) splats_[s.layer][s.pixel] += s.value;
        for (int gd = 0; gd < GD; ++gd) lSum_[size_t(gd)] += out.bSum[size_t(gd)], lCount_[size_t(gd)] += out.bCount[size_t(gd)];
        iterations_ += out.n[0], accepted_ += out.n[1], largeSteps_ += out.n[2], largeAccepted_ += out.n[3];
        counters_ += out.counters;
    }
    for (const Chain& ch : chains_)
        if (ch.live) iterationsAt_[size_t(ch.group * depths_ + ch.depth)] += perChainPerPass_;
    ++passes_;
}

// b of (group, depth): the mean of its bootstrap vectors and of every large
// step its chains have proposed, all independent uniform vectors, pooled with
// equal weight. (Weighing the two means by their estimated variances instead
// was measured to be biased, 30% low on scene4's small fixture: those
// estimates follow the values.)
double MarkovChainIntegrator::bOf(size_t gd) const {
    return (bootMean_[gd] * double(perGroupBootstrap_) + lSum_[gd]) / (double(perGroupBootstrap_) + lCount_[gd]);
}

double MarkovChainIntegrator::groupB(int g) const {
    double b = 0;
    for (int d = 0; d < depths_; ++d) b += bOf(size_t(g * depths_ + d));
    return b;
}

void MarkovChainIntegrator::finishPass(Film& film, int64_t passesDone) const {
    const int G = params_.groups;
    const size_t pixels = size_t(width_) * height_;
    std::vector<double> image(pixels, 0.0), group(pixels);
    for (int g = 0; g < G; ++g) {
        std::fill(group.begin(), group.end(), 0.0);
        for (int d = 0; d < depths_; ++d) {
            const size_t gd = size_t(g * depths_ + d);
            if (iterationsAt_[gd] == 0) continue;
            const double scale = bOf(gd) * double(pixels) / double(iterationsAt_[gd]);
            const std::vector<double>& s = splats_[gd];
            for (size_t i = 0; i < pixels; ++i) group[i] += scale * s[i];
        }
        if (directApart_) {
            // The group's own passes (all of them while it has none yet).
            int64_t n = directPasses_[size_t(g)];
            for (size_t i = 0; i < pixels; ++i) {
                double sum = directSum_[size_t(g)][i];
                if (n == 0) {
                    sum = 0;
                    for (const auto& d : directSum_) sum += d[i];
                }
                group[i] += sum / double(n == 0 ? passesDone : n);
            }
        }
        for (size_t i = 0; i < pixels; ++i) image[i] += group[i] / G;
        if (params_.groupImages) film.setLayer(1 + g, group, passesDone);
    }
    film.setLayer(0, image, passesDone);
}

float MarkovChainIntegrator::sample(const RenderContext& ctx, int px, int py, Sampler& sampler, SampleSink&) const {
    // The image comes from the chains' splats and this term (finishPass).
    if (directApart_) {
        const size_t pixel = size_t(py) * width_ + px;
        const Vec2 u = sampler.get2D(dims::kFilm);
        const Ray ray = ctx.camera.generateRay(float(px) + u.x, float(py) + u.y);
        const auto hit = ctx.scene.intersect(ray);
        float Le = hit ? emittedRadiance(ctx.scene.material(hit->prim), hit->ng, -ray.d) : 0.0f;
        if (Le > 0 && !ctx.scene.media().empty())
            Le *= transmittanceRatio(ctx.scene.media(), ray.o, ray.d, hit->t, sampler.rng(), directMajorant_);
        if (std::isfinite(Le) && Le > 0) directSum_[size_t(currentPass_ % params_.groups)][pixel] += Le;
    }
    return 0;
}

void MarkovChainIntegrator::reportStats(IntegratorStats& st) const {
    reportMethodStats(st);
    const double pixels = double(width_) * height_;
    // b over the image, and its error from the groups' spread (each group's b is independent).
    double s1 = 0, s2 = 0;
    const int G = params_.groups;
    for (int g = 0; g < G && !bootMean_.empty(); ++g) s1 += groupB(g), s2 += groupB(g) * groupB(g);
    const double b = s1 / G;
    st.numbers["b"] = b;
    st.numbers["b_stderr"] = G > 1 ? std::sqrt(std::max(0.0, (s2 / G - b * b) / (G - 1))) : 0.0;
    st.numbers["b_bootstrap"] = bBootstrap_;
    st.numbers["bootstrap_vectors"] = double(perGroupBootstrap_ * params_.groups);
    st.numbers["bootstrap_seconds"] = bootstrapSeconds_;
    st.numbers["chains"] = params_.chains;
    st.numbers["groups"] = params_.groups;
    st.numbers["mutations_per_chain_per_pass"] = double(perChainPerPass_);
    st.numbers["mutations_per_pixel"] = pixels > 0 ? double(iterations_) / pixels : 0;
    st.numbers["acceptance"] = iterations_ > 0 ? double(accepted_) / double(iterations_) : 0;
    st.numbers["large_step_acceptance"] = largeSteps_ > 0 ? double(largeAccepted_) / double(largeSteps_) : 0;
    st.numbers["chain_start_mismatches"] = double(startMismatches_);
    if (zeroGroups_ > 0) st.numbers["groups_without_light"] = double(zeroGroups_);
    st.text["spp"] = "passes; a pass moves every chain " + std::to_string(perChainPerPass_) +
                     " steps (mutations per pixel = passes x chains x steps / pixels)";
}

uint64_t MarkovChainIntegrator::memoryEstimate(const RenderContext& ctx) const {
    const uint64_t pixels = uint64_t(ctx.camera.width()) * ctx.camera.height();
    const uint64_t perChain = std::max<uint64_t>(1, uint64_t(std::llround(params_.mutations * double(pixels) / params_.chains)));
    const uint64_t slots = 2 * uint64_t(2 + dims::kPerBounce * (ctx.maxBounces + 2)) + 1;
    return uint64_t(params_.chains) * (sizeof(Chain) + slots * 40 + perChain * 2 * sizeof(Splat)) +
           uint64_t(params_.bootstrap) * params_.groups * pixels * uint64_t(ctx.maxBounces + 1) * 12 +
           pixels * 8 * uint64_t(params_.groups) * uint64_t(ctx.maxBounces + 2);  // splats per (group, depth), direct
}

}  // namespace tb
