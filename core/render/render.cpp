#include "core/render/render.h"

#include <stdexcept>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>

#include <unistd.h>

namespace tb {

int64_t RenderStats::samples() const { return spp * int64_t(width) * height; }

namespace {

class Progress {
public:
    explicit Progress(bool on) : on_(on), tty_(isatty(2)), start_(std::chrono::steady_clock::now()) {}
    // A redrawn bar on a terminal; one line per 10% into a log file.
    void update(double fraction) {
        if (!on_) return;
        std::lock_guard<std::mutex> lock(m_);
        int pct = static_cast<int>(fraction * 100);
        if (!tty_) pct -= pct % 10;
        if (pct == last_) return;
        last_ = pct;
        const double el = elapsed();
        const double eta = fraction > 0 ? el * (1 - fraction) / fraction : 0;
        const int bar = pct * 30 / 100;
        std::fprintf(stderr, "%s[%.*s%*s] %3d%%  %6.1fs elapsed  ETA %6.1fs%s", tty_ ? "\r" : "", bar,
                     "==============================", 30 - bar, "", pct, el, eta, tty_ ? "" : "\n");
        std::fflush(stderr);
    }
    void done() {
        if (on_ && tty_) std::fprintf(stderr, "\n");
    }
    double elapsed() const {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    }

private:
    bool on_, tty_;
    std::chrono::steady_clock::time_point start_;
    std::mutex m_;
    int last_ = -1;
};

}  // namespace

RenderOutput render(const RenderContext& context, Integrator& integrator, const RenderSettings& settings,
                    const PassCallback& onPass) {
    RenderContext ctx = context;
    ctx.sampler = settings.sampler;
    ctx.plannedSamples = settings.spp;
    const int W = ctx.camera.width(), H = ctx.camera.height();
    const int layers = 1 + static_cast<int>(integrator.extraLayers().size());
    RenderOutput out{Film(W, H, layers), {}};
    out.stats.width = W;
    out.stats.height = H;
    const int ts = settings.tileSize;
    const int tilesX = (W + ts - 1) / ts, tilesY = (H + ts - 1) / ts;
    const int tiles = tilesX * tilesY;
    std::vector<std::vector<Splat>> tileSplats(tiles);
    Counters counted;  // summed per tile under countedMutex
    std::mutex countedMutex;
    std::atomic<int> tilesDone{0};
    std::atomic<int> invalidLogged{0};

    const int64_t maxPasses = settings.timeLimit > 0 ? (settings.spp > 0 ? settings.spp : INT64_MAX) : settings.spp;
    tbb::task_arena arena(settings.threads > 0 ? settings.threads : tbb::task_arena::automatic);
    integrator.prepare(ctx);
    out.film.resizeStats(integrator.statSlots(ctx));
    Progress progress(settings.progress);

    auto checked = [&](float v, int px, int py, int64_t pass) -> float {
        if (std::isfinite(v) && v >= 0) return v;
        ++threadCounters().invalidSamples;
        if (invalidLogged.fetch_add(1) < 8)
            std::fprintf(stderr, "\ninvalid sample value %g at pixel (%d, %d), sample %lld (replay with --seed %llu)\n",
                         double(v), px, py, (long long)pass, (unsigned long long)ctx.seed);
        return 0.0f;
    };

    int64_t pass = 0;
    for (; pass < maxPasses; ++pass) {
        if (settings.timeLimit > 0 && pass > 0 && progress.elapsed() >= settings.timeLimit) break;
        if (settings.cancel && pass > 0 && settings.cancel->load()) {
            out.stats.cancelled = true;
            break;
        }
        tilesDone = 0;
        arena.execute([&] {
            // Inside the arena, so that photon tracing honours --threads too.
            integrator.beginPass(ctx, static_cast<int>(pass));
            tbb::parallel_for(tbb::blocked_range<int>(0, tiles, 1), [&](const tbb::blocked_range<int>& r) {
                for (int tile = r.begin(); tile < r.end(); ++tile) {
                    const Counters before = threadCounters();
                    auto& splats = tileSplats[tile];
                    splats.clear();
                    SampleSink sink(W, H, &splats);
                    const int x0 = (tile % tilesX) * ts, y0 = (tile / tilesX) * ts;
                    for (int py = y0; py < std::min(y0 + ts, H); ++py)
                        for (int px = x0; px < std::min(x0 + ts, W); ++px) {
                            const int pixel = py * W + px;
                            Sampler sampler(settings.sampler, ctx.seed, uint64_t(pixel), uint64_t(pass), settings.spp);
                            sink.extras().clear();
                            const float v = integrator.sample(ctx, px, py, sampler, sink);
                            out.film.add(0, pixel, checked(v, px, py, pass));
                            for (const Splat& e : sink.extras()) out.film.add(e.layer, pixel, checked(e.value, px, py, pass));
                        }
                    for (Splat& s : splats)
                        s.value = s.layer >= kMomentsLayer ? (std::isfinite(s.value) ? s.value : 0.0f)
                                                         : checked(s.value, int(s.pixel % W), int(s.pixel / W), pass);
                    const Counters d = threadCounters() - before;
                    {
                        const std::lock_guard<std::mutex> lock(countedMutex);
                        counted += d;
                    }
                    const int done = ++tilesDone;
                    if (settings.timeLimit > 0)
                        progress.update(std::min(1.0, progress.elapsed() / settings.timeLimit));
                    else
                        progress.update((double(pass) + double(done) / tiles) / double(maxPasses));
                }
            });
        });
        for (const auto& s : tileSplats) out.film.addSplats(s);  // tile order: deterministic
        integrator.finishPass(out.film, pass + 1);
        integrator.endPass(ctx, out.film.stats(), pass + 1);
        if (onPass) onPass(out.film, pass + 1, progress.elapsed());
    }
    progress.done();
    out.stats.spp = pass;
    out.stats.seconds = progress.elapsed();
    out.stats.counters = counted;
    out.stats.counters += integrator.ownCounters();
    return out;
}

}  // namespace tb
