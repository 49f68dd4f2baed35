// A hashed uniform grid for fixed-radius queries (as SmallVCM's HashGrid;
// Teschner et al. 2003's spatial hash): cells of side 2 r_max, so a ball of
// radius r <= r_max around q lies in the 2 x 2 x 2 cells nearest to q; the
// table has one bucket per photon, and photons are sorted by bucket
// (counting sort), so a bucket is a range of a reordered copy of the
// positions (contiguous in memory, like FLANN's reordered points). Buckets that
// several of the 8 cells share are visited once; a photon of another cell
// in the same bucket fails the distance test. k-nearest queries are not its
// job: the integrators that ask for them refuse index=grid.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/photon_map/photon_map.h"
#include "core/photon_map/photon_result_set.h"

namespace tb {

namespace {

class GridIndex final : public PhotonMap::Index {
public:
    GridIndex(const std::vector<Photon>& photons, float maxRadius) {
        if (!(maxRadius > 0) || !std::isfinite(maxRadius))
            throw std::invalid_argument("photon grid: the largest query radius must be a positive number");
        cell_ = 2 * maxRadius * 1.0001f;  // a margin over the float rounding of cell coordinates
        invCell_ = 1 / cell_;
        lo_ = photons[0].p;
        for (const Photon& p : photons) lo_ = {std::min(lo_.x, p.p.x), std::min(lo_.y, p.p.y), std::min(lo_.z, p.p.z)};
        const size_t n = photons.size();
        start_.assign(n + 1, 0);
        order_.resize(n);
        std::vector<uint32_t> bucket(n);
        for (size_t i = 0; i < n; ++i) bucket[i] = bucketOf(cellOf(photons[i].p));
        for (uint32_t b : bucket) ++start_[b + 1];
        for (size_t b = 0; b < n; ++b) start_[b + 1] += start_[b];
        std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
        for (size_t i = 0; i < n; ++i) order_[fill[bucket[i]]++] = uint32_t(i);
        points_.resize(n);
        for (size_t k = 0; k < n; ++k) points_[k] = photons[order_[k]].p;
    }

    void knn(const float*, int, float, std::vector<PhotonNeighbor>&) const override {
        throw std::logic_error("photon grid: answers fixed-radius queries only");
    }

    void withinRadius(const float* q, float r2, std::vector<PhotonNeighbor>& out) const override {
        detail::RadiusCollector c(out, r2);
        // The cell holding q, and toward which neighbour in each axis the ball reaches.
        const float fx = (q[0] - lo_.x) * invCell_, fy = (q[1] - lo_.y) * invCell_, fz = (q[2] - lo_.z) * invCell_;
        const float cx = std::floor(fx), cy = std::floor(fy), cz = std::floor(fz);
        const int64_t x0 = int64_t(cx), y0 = int64_t(cy), z0 = int64_t(cz);
        const int64_t x1 = x0 + (fx - cx < 0.5f ? -1 : 1), y1 = y0 + (fy - cy < 0.5f ? -1 : 1), z1 = z0 + (fz - cz < 0.5f ? -1 : 1);
        uint32_t seen[8];
        int nSeen = 0;
        for (int64_t x : {x0, x1})
            for (int64_t y : {y0, y1})
                for (int64_t z : {z0, z1}) {
                    const uint32_t b = bucketOf({x, y, z});
                    if (std::find(seen, seen + nSeen, b) != seen + nSeen) continue;
                    seen[nSeen++] = b;
                    for (uint32_t k = start_[b]; k < start_[b + 1]; ++k) {
                        // The same float expression as the trees' L2 and the brute force.
                        const float dx = q[0] - points_[k].x, dy = q[1] - points_[k].y, dz = q[2] - points_[k].z;
                        c.add(dx * dx + dy * dy + dz * dz, order_[k]);
                    }
                }
    }

    uint64_t bytes() const override {
        return (start_.size() + order_.size()) * sizeof(uint32_t) + points_.size() * sizeof(Vec3);
    }

private:
    struct Cell {
        int64_t x, y, z;
    };
    Cell cellOf(Vec3 p) const {
        return {int64_t(std::floor((p.x - lo_.x) * invCell_)), int64_t(std::floor((p.y - lo_.y) * invCell_)),
                int64_t(std::floor((p.z - lo_.z) * invCell_))};
    }
    // Teschner et al. 2003: (x p1 xor y p2 xor z p3) mod table size.
    uint32_t bucketOf(Cell c) const {
        const uint64_t h = (uint64_t(c.x) * 73856093u) ^ (uint64_t(c.y) * 19349663u) ^ (uint64_t(c.z) * 83492791u);
        return uint32_t(h % uint64_t(order_.size()));
    }

    float cell_ = 0, invCell_ = 0;
    Vec3 lo_;
    std::vector<uint32_t> start_, order_;
    std::vector<Vec3> points_;
};

}  // namespace

std::unique_ptr<PhotonMap::Index> makeGridIndex(const std::vector<Photon>& photons, float maxRadius) {
    return std::make_unique<GridIndex>(photons, maxRadius);
}

}  // namespace tb
