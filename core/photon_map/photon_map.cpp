// FLANN behind PhotonMap (the only file that includes FLANN: its index
// templates cost seconds to compile). KDTreeSingleIndex with leaf size 10 and
// reordered points: one exact k-d tree, which is what a photon map needs.
#include "core/photon_map/photon_map.h"

#include <flann/flann.hpp>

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

// FLANN's result-set interface over our collectors (virtual calls per leaf point).
struct FlannKnn final : flann::ResultSet<float> {
    detail::KnnCollector c;
    FlannKnn(std::vector<PhotonNeighbor>& o, int k, float maxDist2) : c(o, k, maxDist2) {}
    bool full() const override { return true; }
    void addPoint(float dist, size_t index) override { c.add(dist, index); }
    float worstDist() const override { return c.worst(); }
};

struct FlannRadius final : flann::ResultSet<float> {
    detail::RadiusCollector c;
    FlannRadius(std::vector<PhotonNeighbor>& o, float r2) : c(o, r2) {}
    bool full() const override { return true; }
    void addPoint(float dist, size_t index) override { c.add(dist, index); }
    float worstDist() const override { return c.r2; }
};

class FlannIndex final : public PhotonMap::Index {
public:
    explicit FlannIndex(const std::vector<Photon>& photons) : points_(photons.size() * 3) {
        for (size_t i = 0; i < photons.size(); ++i) {
            points_[3 * i] = photons[i].p.x, points_[3 * i + 1] = photons[i].p.y, points_[3 * i + 2] = photons[i].p.z;
        }
        const flann::Matrix<float> m(points_.data(), photons.size(), 3);
        index_ = std::make_unique<flann::KDTreeSingleIndex<flann::L2<float>>>(m, flann::KDTreeSingleIndexParams(10, true));
        index_->buildIndex();
        // With reorder = true the index keeps its own copy of the points.
        points_.clear();
        points_.shrink_to_fit();
    }
    void knn(const float* q, int k, float maxDist2, std::vector<PhotonNeighbor>& out) const override {
        FlannKnn rs(out, k, maxDist2);
        index_->findNeighbors(rs, q, params_);
        rs.c.finish();
    }
    void withinRadius(const float* q, float r2, std::vector<PhotonNeighbor>& out) const override {
        FlannRadius rs(out, r2);
        index_->findNeighbors(rs, q, params_);
    }
    uint64_t bytes() const override {
        // Nodes (pool) and the permutation (usedMemory), plus the reordered 3-float copy.
        return uint64_t(index_->usedMemory()) + uint64_t(index_->size()) * 3 * sizeof(float);
    }

private:
    std::vector<float> points_;
    std::unique_ptr<flann::KDTreeSingleIndex<flann::L2<float>>> index_;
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

void PhotonMap::build(std::vector<Photon> photons, float maxQueryRadius) {
    const auto t0 = std::chrono::steady_clock::now();
    index_.reset();
    if (kind_ == PhotonIndexKind::Grid && !photons.empty() && !(maxQueryRadius > 0))
        throw std::invalid_argument("photon grid: the largest query radius must be a positive number");
    PhotonGridLayout layout;
    if (maxQueryRadius > 0 && !photons.empty()) {
        layout = photonGridLayout(photons, maxQueryRadius);
        photons_.resize(photons.size());
        for (size_t k = 0; k < photons.size(); ++k) photons_[k] = photons[layout.order[k]];
    } else {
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
