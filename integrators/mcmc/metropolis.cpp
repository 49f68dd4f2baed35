#include "integrators/mcmc/metropolis.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/render/film.h"

namespace tb {

std::vector<ParamSpec> metropolisParams() {
    return {{"large_step", "0.3", "probability of a large step (a fresh uniform vector) per mutation"},
            {"chains", "1024", "Markov chains (a multiple of groups), started by resampling the bootstrap"},
            {"bootstrap", "65536", "independent vectors that estimate b = E[I] and seed the chains' starts"},
            {"mutations", "1", "mutations per pixel per pass, over all chains"},
            {"small_step", "0.015625", "s2 of Kelemen's exponential perturbation (s1 = s2 / 16)"},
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
    if (m.bootstrap < m.groups) throw ParamError("parameter 'bootstrap': expected at least one vector per group");
    if (!(m.mutations > 0)) throw ParamError("parameter 'mutations': expected > 0");
    if (!(m.smallStep > 0 && m.smallStep <= 0.5f)) throw ParamError("parameter 'small_step': expected in (0, 0.5]");
    return m;
}

float acceptance(float Ix, float Iy) {
    if (!(Ix > 0)) return 1;
    return std::min(1.0f, Iy / Ix);
}

SplatWeights splatWeights(float Ix, float Iy, float a, float b, float pLarge, bool largeStep) {
    SplatWeights w;
    if (!(b > 0)) return w;
    // Kelemen et al. 2002, sec. 5: the chain's state (density I / b) and the
    // large step (density 1, pLarge of the iterations) by the balance heuristic.
    if (Ix > 0) w.current = (1 - a) / (Ix / b + pLarge);
    if (Iy > 0) w.proposal = (a + (largeStep ? 1.0f : 0.0f)) / (Iy / b + pLarge);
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
    if (params_.chains / params_.groups < depths_)
        throw ParamError(name() + ": parameter 'chains': expected at least " + std::to_string(depths_) +
                         " per group (one per path length), got " + std::to_string(params_.chains / params_.groups));
    width_ = ctx.camera.width(), height_ = ctx.camera.height();
    const double pixels = double(width_) * height_;
    perChainPerPass_ = std::max<int64_t>(1, std::llround(params_.mutations * pixels / params_.chains));
    perGroupBootstrap_ = params_.bootstrap / params_.groups;
    chains_.clear();
    passes_ = iterations_ = accepted_ = largeSteps_ = largeAccepted_ = startMismatches_ = zeroGroups_ = 0;
    counters_ = {};
}

PrimarySamples MarkovChainIntegrator::freshSamples(const RenderContext& ctx, uint64_t stream) const {
    PrimarySamples x(ctx.seed, stream, params_.smallStep);
    return x;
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
                x.startIteration(true);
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
    b_.assign(size_t(G), 0.0);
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
            b_[size_t(g)] += bd[size_t(d)];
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
                const double share = double(perGroup) * bd[size_t(d)] / b_[size_t(g)];
                const int k = std::max(1, int(share));
                chainsAt[size_t(g * D + d)] = k, given += k;
                remainder[size_t(d)] = share - k;
            }
        while (given > perGroup) {  // the floor of one chain per depth overdrew: take from the largest
            const int d = int(std::max_element(chainsAt.begin() + g * D, chainsAt.begin() + (g + 1) * D) - (chainsAt.begin() + g * D));
            --chainsAt[size_t(g * D + d)], --given;
        }
        while (given < perGroup && b_[size_t(g)] > 0) {
            const int d = int(std::max_element(remainder.begin(), remainder.end()) - remainder.begin());
            ++chainsAt[size_t(g * D + d)], ++given;
            remainder[size_t(d)] -= 1;
        }
    }
    for (int k = 0; k < G * D; ++k) firstChain[size_t(k + 1)] = firstChain[size_t(k)] + chainsAt[size_t(k)];
    bMean_ = s1 / double(total);
    bStderr_ = total > 1 ? std::sqrt(std::max(0.0, (s2 / double(total) - bMean_ * bMean_) / double(total - 1))) : 0.0;

    // Chain starts: vector i of the chain's group and depth with probability I_i / sum I.
    const double pixels = double(width_) * height_;
    chains_.clear();
    chains_.reserve(size_t(C));
    for (int c = 0; c < C; ++c) chains_.push_back({freshSamples(ctx, 0), {}, 0, 0, 0, 0, false});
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
            ch.norm = float(cdfGD.back() / double(n));
            // This depth's image from its own chains; the group's image is the
            // sum over depths, the pass's image the mean over groups.
            ch.scale = float(pixels / (double(G) * chainsAt[size_t(gd)] * double(perChainPerPass_)));
            ch.x = freshSamples(ctx, uint64_t(stream));
            ch.x.startIteration(true);
            ch.current = path(ctx, ch.x, ch.depth);  // the bootstrap's path again
            ch.x.accept();
            if (ch.current.f != w[size_t(stream)]) ++mismatches[size_t(c)];
            ch.x.reseed(ctx.seed, 0x100000000ull + uint64_t(c));
            ch.live = ch.current.f > 0;
        }
    });
    for (int64_t m : mismatches) startMismatches_ += m;
    zeroGroups_ = 0;
    for (int g = 0; g < G; ++g) zeroGroups_ += !(b_[size_t(g)] > 0);
    bootstrapSeconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void MarkovChainIntegrator::beginPass(const RenderContext& ctx, int pass) {
    beginMethodPass(ctx, pass);
    if (pass == 0) bootstrap(ctx);  // inside the first pass, so that its time counts
    const int G = params_.groups, C = params_.chains;
    const size_t pixels = size_t(width_) * height_;
    passImage_.assign(pixels, 0.0);
    if (params_.groupImages) groupImage_.assign(size_t(G), std::vector<double>(pixels, 0.0));
    constexpr int kChunk = 4;
    const int chunks = (C + kChunk - 1) / kChunk;
    std::vector<std::vector<Splat>> splats(static_cast<size_t>(chunks));
    std::vector<std::array<int64_t, 6>> counts(static_cast<size_t>(chunks), {0, 0, 0, 0, 0, 0});
    tbb::parallel_for(tbb::blocked_range<int>(0, chunks, 1), [&](const tbb::blocked_range<int>& r) {
        for (int k = r.begin(); k < r.end(); ++k) {
            const Counters before = threadCounters();
            auto& out = splats[size_t(k)];
            out.reserve(size_t(kChunk * perChainPerPass_ * 2));
            for (int c = k * kChunk; c < std::min(C, (k + 1) * kChunk); ++c) {
                Chain& ch = chains_[size_t(c)];
                if (!ch.live) continue;
                const uint32_t group = uint32_t(ch.group);
                auto pathFn = [&](PrimarySamples& x) { return path(ctx, x, ch.depth); };
                auto splatFn = [&](const PathSample& p, float weight) {
                    const int px = std::clamp(int(p.x), 0, width_ - 1), py = std::clamp(int(p.y), 0, height_ - 1);
                    out.push_back({group, uint32_t(py * width_ + px), weight * p.f * ch.scale});
                };
                for (int64_t m = 0; m < perChainPerPass_; ++m) {
                    const bool ok = metropolisStep(ch.x, ch.current, ch.norm, params_.largeStep, pathFn, splatFn);
                    auto& n = counts[size_t(k)];
                    ++n[0], n[1] += ok;
                    if (ch.x.largeStep()) ++n[2], n[3] += ok;
                }
            }
            const Counters d = threadCounters() - before;
            counts[size_t(k)][4] = int64_t(d.rays), counts[size_t(k)][5] = int64_t(d.shadowRays);
        }
    });
    for (size_t k = 0; k < splats.size(); ++k) {
        for (const Splat& s : splats[k]) {
            if (!std::isfinite(s.value)) continue;
            passImage_[s.pixel] += s.value;
            if (params_.groupImages) groupImage_[s.layer][s.pixel] += double(G) * s.value;
        }
        iterations_ += counts[k][0], accepted_ += counts[k][1], largeSteps_ += counts[k][2], largeAccepted_ += counts[k][3];
        counters_.rays += uint64_t(counts[k][4]), counters_.shadowRays += uint64_t(counts[k][5]);
    }
    ++passes_;
}

float MarkovChainIntegrator::sample(const RenderContext&, int px, int py, Sampler&, SampleSink& sink) const {
    const size_t i = size_t(py) * width_ + px;
    if (params_.groupImages)
        for (int g = 0; g < params_.groups; ++g) sink.addPixel(1 + g, float(groupImage_[size_t(g)][i]));
    return float(passImage_[i]);
}

void MarkovChainIntegrator::reportStats(IntegratorStats& st) const {
    reportMethodStats(st);
    const double pixels = double(width_) * height_;
    st.numbers["b"] = bMean_;
    st.numbers["b_stderr"] = bStderr_;
    st.numbers["bootstrap"] = double(params_.bootstrap);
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
           uint64_t(params_.bootstrap) * uint64_t(ctx.maxBounces + 1) * 12 +
           pixels * 8 * (1 + (params_.groupImages ? uint64_t(params_.groups) : 0));
}

}  // namespace tb
