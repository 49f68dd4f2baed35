#include "core/lights/light_cache.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/sampling/rng.h"

namespace tb {

namespace {

// Walker's alias table by Vose's method, in double: for bucket i keep light
// i with probability threshold_i, else take alias_i. The probabilities are
// then recomputed from the table itself, so pmf is what sampling does.
void buildAlias(const std::vector<double>& p, SpatialLightCache::Entry* out, int n);

}  // namespace

SpatialLightCache::SpatialLightCache(const Scene& scene) : scene_(scene), lights_(scene.lightCount()) {
    constexpr int kLanes = LightSampler::Block::kLanes;
    blocks_.assign((lights_ + kLanes - 1) / kLanes, LightSampler::Block::empty());
    power_.resize(lights_);
    double total = 0;
    for (int l = 0; l < lights_; ++l) {
        const Primitive& prim = scene.primitive(scene.lightPrim(l));
        blocks_[l / kLanes].set(l % kLanes, LightSampler::NodeBounds::from(lightBounds(prim)));
        power_[l] = double(prim.material.Le) * prim.area;
        total += power_[l];
    }
    for (double& w : power_) w = total > 0 ? w / total : 1.0 / lights_;
    // Cells a sixth of the spacing the luminaires would have if spread evenly
    // through the scene's box (scene10: 0.8 m in rooms of 6 m); coarser where
    // that would need more than 2^21 cells or 1024 along an axis.
    const Vec3 lo = scene.boundsMin(), hi = scene.boundsMax();
    const Vec3 ext = hi - lo;
    const float big = std::max({ext.x, ext.y, ext.z, 1e-3f});
    const float ex = std::max(ext.x, big * 1e-3f), ey = std::max(ext.y, big * 1e-3f), ez = std::max(ext.z, big * 1e-3f);
    h_ = std::cbrt(ex * ey * ez / float(std::max(1, lights_))) / 6;
    for (;; h_ *= 1.25f) {
        const double rx = std::ceil(double(ex) / h_), ry = std::ceil(double(ey) / h_), rz = std::ceil(double(ez) / h_);
        if (std::max({rx, ry, rz}) > 1024 || rx * ry * rz > double(1 << 21)) continue;
        res_[0] = std::max(1, int(rx)), res_[1] = std::max(1, int(ry)), res_[2] = std::max(1, int(rz));
        break;
    }
    invH_ = 1 / h_;
    // Centre the grid on the box (it overhangs by less than a cell).
    origin_ = lo - Vec3{res_[0] * h_ - ext.x, res_[1] * h_ - ext.y, res_[2] * h_ - ext.z} * 0.5f;
    cells_ = std::make_unique<std::atomic<Cell*>[]>(cellCount());
    for (int i = 0; i < cellCount(); ++i) cells_[i].store(nullptr, std::memory_order_relaxed);
}

SpatialLightCache::~SpatialLightCache() {
    for (int i = 0; i < cellCount(); ++i) delete cells_[i].load(std::memory_order_relaxed);
}

int SpatialLightCache::cellIndex(Vec3 p) const {
    const Vec3 g = (p - origin_) * invH_;
    // Points outside the grid (media, rounding) take the nearest cell; NaN gives cell 0.
    auto axis = [](float v, int res) { return v >= 0 ? (v < float(res) ? static_cast<int>(v) : res - 1) : 0; };
    return (axis(g.z, res_[2]) * res_[1] + axis(g.y, res_[1])) * res_[0] + axis(g.x, res_[0]);
}

const SpatialLightCache::Cell& SpatialLightCache::publish(int index) const {
    const auto t0 = std::chrono::steady_clock::now();
    std::unique_ptr<Cell> fresh = build(index);
    Cell* expected = nullptr;
    const bool won = cells_[index].compare_exchange_strong(expected, fresh.get(), std::memory_order_acq_rel,
                                                           std::memory_order_acquire);
    buildNs_.fetch_add(std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count(),
                       std::memory_order_relaxed);
    if (!won) return *expected;  // another thread's identical cell
    built_.fetch_add(1, std::memory_order_relaxed);
    return *fresh.release();
}

std::unique_ptr<SpatialLightCache::Cell> SpatialLightCache::build(int index) const {
    const int ix = index % res_[0], iy = (index / res_[0]) % res_[1], iz = index / (res_[0] * res_[1]);
    const Vec3 corner = origin_ + Vec3{float(ix), float(iy), float(iz)} * h_;
    Rng rng(0x11c4e5ull, uint64_t(index), 0);
    std::vector<double> q(lights_, 0.0);
    std::vector<float> imp(lights_), w(lights_);
    int used = 0;
    for (int k = 0; k < kPoints; ++k) {
        const float jx = rng.uniform(), jy = rng.uniform(), jz = rng.uniform();
        const Vec3 x = corner + Vec3{(float(k & 1) + jx) * 0.5f, (float((k >> 1) & 1) + jy) * 0.5f,
                                     (float(k >> 2) + jz) * 0.5f} * h_;
        float sumI = 0;
        for (size_t b = 0; b < blocks_.size(); ++b) {
            constexpr int kLanes = LightSampler::Block::kLanes;
            alignas(16) float num[kLanes], d2[kLanes];
            LightSampler::importanceBlock(blocks_[b], x, Vec3{0, 0, 0}, num, d2);
            for (int lane = 0; lane < kLanes && int(b) * kLanes + lane < lights_; ++lane) {
                imp[b * kLanes + lane] = num[lane] / d2[lane];
                sumI += imp[b * kLanes + lane];
            }
        }
        if (!(sumI > 0)) continue;
        float sumW = 0;
        for (int l = 0; l < lights_; ++l) {
            float visible = 0;
            if (imp[l] >= kTau * sumI) {
                const Primitive& prim = scene_.primitive(scene_.lightPrim(l));
                Vec3 lp, ng;
                samplePrimitiveArea(prim, {rng.uniform(), rng.uniform()}, &lp, &ng);
                if (dot(ng, x - lp) > 0) {
                    const Vec3 target = offsetRayOrigin(lp, ng, x - lp);
                    visible = scene_.occluded({x, target - x, 1.0f - 1e-4f}) ? 0.0f : 1.0f;
                }
            }
            w[l] = imp[l] * (kBeta + (1 - kBeta) * visible);
            sumW += w[l];
        }
        for (int l = 0; l < lights_; ++l) q[l] += double(w[l]) / sumW;
        ++used;
    }
    std::vector<double> p(lights_);
    for (int l = 0; l < lights_; ++l)
        p[l] = (1 - kAlpha) * (used > 0 ? q[l] / used : power_[l]) + kAlpha * power_[l];
    auto cell = std::make_unique<Cell>();
    cell->entries = std::make_unique<Entry[]>(lights_);
    buildAlias(p, cell->entries.get(), lights_);
    return cell;
}

uint64_t SpatialLightCache::memoryBytes() const {
    return sizeof(*this) + uint64_t(cellCount()) * sizeof(std::atomic<Cell*>) +
           blocks_.capacity() * sizeof(LightSampler::Block) + power_.capacity() * sizeof(double) +
           uint64_t(cellsBuilt()) * (sizeof(Cell) + uint64_t(lights_) * sizeof(Entry));
}

void reportLightSampler(const LightSampler& lights, IntegratorStats& st) {
    st.text["light_sampler"] = lightSamplerName(lights.kind());
    st.numbers["light_sampler_build_ms"] = lights.buildSeconds() * 1e3;
    st.numbers["light_sampler_bytes"] = double(lights.memoryBytes());
    st.numbers["light_sampler_nodes"] = lights.nodeCount();
    if (const SpatialLightCache* c = lights.cache()) {
        st.numbers["light_sampler_cells"] = c->cellsBuilt();
        st.numbers["light_sampler_cell_build_ms"] = c->cellBuildSeconds() * 1e3;
        st.numbers["light_sampler_cell_m"] = c->cellSize();
    }
}

namespace {

void buildAlias(const std::vector<double>& p, SpatialLightCache::Entry* out, int n) {
    double total = 0;
    for (double v : p) total += v;
    std::vector<double> scaled(n);
    std::vector<int> small, large;
    for (int i = 0; i < n; ++i) {
        scaled[i] = p[i] / total * n;
        (scaled[i] < 1 ? small : large).push_back(i);
        out[i].alias = i;
    }
    std::vector<double> keep(n, 1.0);
    while (!small.empty() && !large.empty()) {
        const int s = small.back(), g = large.back();
        small.pop_back();
        keep[s] = scaled[s];
        out[s].alias = g;
        scaled[g] -= 1 - scaled[s];
        if (scaled[g] < 1) {
            large.pop_back();
            small.push_back(g);
        }
    }
    // What remains is 1 up to rounding: those buckets keep their own light.
    for (int i = 0; i < n; ++i) out[i].threshold = keep[i] >= 1 ? 2.0f : float(keep[i]);
    // The probability the table gives each light: its own bucket's kept
    // share plus what other buckets hand to it, over n buckets.
    std::vector<double> prob(n, 0.0);
    for (int i = 0; i < n; ++i) {
        const double t = std::min(1.0, double(out[i].threshold));
        prob[i] += t;
        if (out[i].alias != i) prob[out[i].alias] += 1 - t;
    }
    for (int i = 0; i < n; ++i) out[i].pmf = float(prob[i] / n);
}

}  // namespace

}  // namespace tb
