// FLANN behind PhotonMap (the only file that includes FLANN: its index
// templates cost seconds to compile). KDTreeSingleIndex with leaf size 20 and
// reordered points: an exact k-d tree, which is what a photon map needs (two
// of them, built in parallel, for large maps).
#include "core/photon_map/photon_map.h"

#include <flann/flann.hpp>

#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <stdexcept>

#include "core/photon_map/photon_result_set.h"

namespace tb {

PhotonIndexKind parsePhotonIndexKind(const std::string& s) {
    if (s == "flann") return PhotonIndexKind::Flann;
    if (s == "nanoflann") return PhotonIndexKind::Nanoflann;
    if (s == "grid") return PhotonIndexKind::Grid;
    throw std::invalid_argument("photon index '" + s + "' (valid: flann, nanoflann, grid)");
}

const char* photonIndexName(PhotonIndexKind k) {
    return k == PhotonIndexKind::Flann ? "flann" : k == PhotonIndexKind::Nanoflann ? "nanoflann" : "grid";
}

namespace {

// FLANN's result-set interface over our collectors (virtual calls per leaf
// point); `global` maps a subtree's point numbers to photon indices.
struct FlannKnn final : flann::ResultSet<float> {
    detail::KnnCollector c;
    const uint32_t* global = nullptr;
    FlannKnn(std::vector<PhotonNeighbor>& o, int k, float maxDist2) : c(o, k, maxDist2) {}
    bool full() const override { return true; }
    void addPoint(float dist, size_t index) override { c.add(dist, global[index]); }
    float worstDist() const override { return c.worst(); }
};

struct FlannRadius final : flann::ResultSet<float> {
    detail::RadiusCollector c;
    const uint32_t* global = nullptr;
    FlannRadius(std::vector<PhotonNeighbor>& o, float r2) : c(o, r2) {}
    bool full() const override { return true; }
    void addPoint(float dist, size_t index) override { c.add(dist, global[index]); }
    float worstDist() const override { return c.r2; }
};

// Above this many photons the index is two trees, one per half of the photons
// split at the median of the bounds' longest axis, built in parallel (FLANN's
// build is serial). A query searches the half it lies in first; the other's
// search starts from the distance already found, so it is pruned at its root
// unless the ball crosses the split plane.
constexpr size_t kFlannSplitAbove = 200000;

class FlannIndex final : public PhotonMap::Index {
    struct Tree {
        std::vector<uint32_t> global;  // photon index of each of its points
        std::unique_ptr<flann::KDTreeSingleIndex<flann::L2<float>>> index;
    };

public:
    explicit FlannIndex(const std::vector<Photon>& photons) {
        const size_t n = photons.size();
        std::vector<uint32_t> ids(n);
        for (size_t i = 0; i < n; ++i) ids[i] = uint32_t(i);
        if (n <= kFlannSplitAbove) {
            trees_.resize(1);
            build(trees_[0], photons, std::move(ids));
            return;
        }
        Vec3 lo = photons[0].p, hi = photons[0].p;
        for (const Photon& p : photons) {
            lo = {std::min(lo.x, p.p.x), std::min(lo.y, p.p.y), std::min(lo.z, p.p.z)};
            hi = {std::max(hi.x, p.p.x), std::max(hi.y, p.p.y), std::max(hi.z, p.p.z)};
        }
        const Vec3 e = hi - lo;
        axis_ = e.x >= e.y && e.x >= e.z ? 0 : e.y >= e.z ? 1 : 2;
        auto key = [&](uint32_t i) { return photons[i].p[axis_]; };
        const size_t half = n / 2;
        std::nth_element(ids.begin(), ids.begin() + std::ptrdiff_t(half), ids.end(), [&](uint32_t a, uint32_t b) {
            return key(a) < key(b) || (key(a) == key(b) && a < b);
        });
        split_ = key(ids[half]);
        trees_.resize(2);
        std::vector<uint32_t> upper(ids.begin() + std::ptrdiff_t(half), ids.end());
        ids.resize(half);
        tbb::parallel_invoke([&] { build(trees_[0], photons, std::move(ids)); },
                             [&] { build(trees_[1], photons, std::move(upper)); });
    }
    void knn(const float* q, int k, float maxDist2, std::vector<PhotonNeighbor>& out) const override {
        FlannKnn rs(out, k, maxDist2);
        for (const Tree* t : order(q)) {
            if (!t) break;
            rs.global = t->global.data();
            t->index->findNeighbors(rs, q, params_);
        }
        rs.c.finish();
    }
    void withinRadius(const float* q, float r2, std::vector<PhotonNeighbor>& out) const override {
        FlannRadius rs(out, r2);
        for (const Tree* t : order(q)) {
            if (!t) break;
            rs.global = t->global.data();
            t->index->findNeighbors(rs, q, params_);
        }
    }
    uint64_t bytes() const override {
        // Nodes (pool) and the permutation (usedMemory), the reordered 3-float copy, the photon indices.
        uint64_t b = 0;
        for (const Tree& t : trees_)
            b += uint64_t(t.index->usedMemory()) + uint64_t(t.index->size()) * (3 * sizeof(float) + sizeof(uint32_t));
        return b;
    }

private:
    static void build(Tree& t, const std::vector<Photon>& photons, std::vector<uint32_t> ids) {
        t.global = std::move(ids);
        std::vector<float> points(t.global.size() * 3);
        for (size_t i = 0; i < t.global.size(); ++i) {
            const Vec3 p = photons[t.global[i]].p;
            points[3 * i] = p.x, points[3 * i + 1] = p.y, points[3 * i + 2] = p.z;
        }
        const flann::Matrix<float> m(points.data(), t.global.size(), 3);
        t.index = std::make_unique<flann::KDTreeSingleIndex<flann::L2<float>>>(m, flann::KDTreeSingleIndexParams(20, true));
        t.index->buildIndex();  // with reorder = true the index keeps its own copy of the points
    }
    // The tree(s), the one holding q's side first.
    std::array<const Tree*, 2> order(const float* q) const {
        if (trees_.size() == 1) return {&trees_[0], nullptr};
        return q[axis_] < split_ ? std::array<const Tree*, 2>{&trees_[0], &trees_[1]}
                                 : std::array<const Tree*, 2>{&trees_[1], &trees_[0]};
    }

    std::vector<Tree> trees_;
    int axis_ = 0;
    float split_ = 0;
    flann::SearchParams params_{flann::FLANN_CHECKS_UNLIMITED, 0.0f, false};
};

}  // namespace

std::unique_ptr<PhotonMap::Index> makeFlannIndex(const std::vector<Photon>& photons) {
    return std::make_unique<FlannIndex>(photons);
}

PhotonMap::PhotonMap(PhotonIndexKind kind) : kind_(kind) {}
PhotonMap::~PhotonMap() = default;
PhotonMap::PhotonMap(PhotonMap&&) noexcept = default;
PhotonMap& PhotonMap::operator=(PhotonMap&&) noexcept = default;

void PhotonMap::build(std::vector<Photon> photons, float maxQueryRadius, std::vector<uint32_t>* source) {
    const auto t0 = std::chrono::steady_clock::now();
    index_.reset();
    if (kind_ == PhotonIndexKind::Grid && !photons.empty() && !(maxQueryRadius > 0))
        throw std::invalid_argument("photon grid: the largest query radius must be a positive number");
    PhotonGridLayout layout;
    if (maxQueryRadius > 0 && !photons.empty()) {
        layout = photonGridLayout(photons, maxQueryRadius);
        photons_.resize(photons.size());
        for (size_t k = 0; k < photons.size(); ++k) photons_[k] = photons[layout.order[k]];
        if (source) *source = layout.order;
    } else {
        if (source) {
            source->resize(photons.size());
            for (size_t k = 0; k < photons.size(); ++k) (*source)[k] = uint32_t(k);
        }
        photons_ = std::move(photons);
    }
    if (!photons_.empty()) {
        switch (kind_) {
            case PhotonIndexKind::Flann: index_ = makeFlannIndex(photons_); break;
            case PhotonIndexKind::Nanoflann: index_ = makeNanoflannIndex(photons_); break;
            case PhotonIndexKind::Grid: index_ = makeGridIndex(photons_, std::move(layout)); break;
        }
    }
    buildSeconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void PhotonMap::knn(Vec3 q, int k, float maxDist2, std::vector<PhotonNeighbor>& out) const {
    if (!index_) {
        out.clear();
        return;
    }
    const float v[3] = {q.x, q.y, q.z};
    index_->knn(v, k, maxDist2, out);
}

void PhotonMap::withinRadius(Vec3 q, float r2, std::vector<PhotonNeighbor>& out) const {
    if (!index_) {
        out.clear();
        return;
    }
    const float v[3] = {q.x, q.y, q.z};
    index_->withinRadius(v, r2, out);
}

uint64_t PhotonMap::bytes() const {
    return photons_.size() * sizeof(Photon) + (index_ ? index_->bytes() : 0);
}

void knnBruteForce(const std::vector<Photon>& photons, Vec3 q, int k, float maxDist2, std::vector<PhotonNeighbor>& out) {
    detail::KnnCollector c(out, k, maxDist2);
    for (size_t i = 0; i < photons.size(); ++i) {
        // The same float expression as the trees' L2: (a - b)^2 summed in x, y, z order.
        const float dx = q.x - photons[i].p.x, dy = q.y - photons[i].p.y, dz = q.z - photons[i].p.z;
        c.add(dx * dx + dy * dy + dz * dz, i);
    }
    c.finish();
}

void withinRadiusBruteForce(const std::vector<Photon>& photons, Vec3 q, float r2, std::vector<PhotonNeighbor>& out) {
    detail::RadiusCollector c(out, r2);
    for (size_t i = 0; i < photons.size(); ++i) {
        const float dx = q.x - photons[i].p.x, dy = q.y - photons[i].p.y, dz = q.z - photons[i].p.z;
        c.add(dx * dx + dy * dy + dz * dz, i);
    }
}

}  // namespace tb
