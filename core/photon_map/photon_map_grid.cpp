// A hashed uniform grid for fixed-radius queries (as SmallVCM's HashGrid;
// Teschner et al. 2003's spatial hash): cells of side 2 r_max, so a ball of
// radius r <= r_max around q lies in the 2 x 2 x 2 cells nearest to q (cells
// of side r_max, up to 3 x 3 x 3 of them, were measured slower: the empty
// ones hash to buckets of other cells' photons); the
// table has one bucket per photon, and photons are sorted by bucket
// (counting sort; PhotonMap::build puts the photons themselves in that
// order), so a bucket is a range of the photons and of a copy of their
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

PhotonGridLayout photonGridLayout(const std::vector<Photon>& photons, float maxRadius) {
    if (!(maxRadius > 0) || !std::isfinite(maxRadius))
        throw std::invalid_argument("photon grid: the largest query radius must be a positive number");
    PhotonGridLayout g;
    g.cell = 2 * maxRadius * 1.0001f;  // a margin over the float rounding of cell coordinates
    g.invCell = 1 / g.cell;
    const size_t n = photons.size();
    g.buckets = uint32_t(n);
    if (n == 0) return g;
    g.lo = photons[0].p;
    for (const Photon& p : photons) g.lo = {std::min(g.lo.x, p.p.x), std::min(g.lo.y, p.p.y), std::min(g.lo.z, p.p.z)};
    g.start.assign(n + 1, 0);
    g.order.resize(n);
    std::vector<uint32_t> bucket(n);
    for (size_t i = 0; i < n; ++i) bucket[i] = g.bucketOf(g.cellOf(photons[i].p));
    for (uint32_t b : bucket) ++g.start[b + 1];
    for (size_t b = 0; b < n; ++b) g.start[b + 1] += g.start[b];
    std::vector<uint32_t> fill(g.start.begin(), g.start.end() - 1);
    for (size_t i = 0; i < n; ++i) g.order[fill[bucket[i]]++] = uint32_t(i);
    return g;
}

namespace {

// Photons already in the layout's order (PhotonMap::build permutes them), so
// bucket b holds photons start[b] .. start[b + 1] - 1 themselves.
class GridIndex final : public PhotonMap::Index {
public:
    GridIndex(const std::vector<Photon>& photons, PhotonGridLayout layout) : g_(std::move(layout)), points_(photons.size()) {
        for (size_t k = 0; k < photons.size(); ++k) points_[k] = photons[k].p;
        g_.order.clear();
        g_.order.shrink_to_fit();
    }

    void knn(const float*, int, float, std::vector<PhotonNeighbor>&) const override {
        throw std::logic_error("photon grid: answers fixed-radius queries only");
    }

    void withinRadius(const float* q, float r2, std::vector<PhotonNeighbor>& out) const override {
        detail::RadiusCollector c(out, r2);
        // The cell holding q, and toward which neighbour in each axis the ball reaches.
        const float fx = (q[0] - g_.lo.x) * g_.invCell, fy = (q[1] - g_.lo.y) * g_.invCell, fz = (q[2] - g_.lo.z) * g_.invCell;
        const float cx = std::floor(fx), cy = std::floor(fy), cz = std::floor(fz);
        const int64_t x0 = int64_t(cx), y0 = int64_t(cy), z0 = int64_t(cz);
        const int64_t x1 = x0 + (fx - cx < 0.5f ? -1 : 1), y1 = y0 + (fy - cy < 0.5f ? -1 : 1), z1 = z0 + (fz - cz < 0.5f ? -1 : 1);
        uint32_t seen[8];
        int nSeen = 0;
        for (int64_t x : {x0, x1})
            for (int64_t y : {y0, y1})
                for (int64_t z : {z0, z1}) {
                    const uint32_t b = g_.bucketOf({x, y, z});
                    if (std::find(seen, seen + nSeen, b) != seen + nSeen) continue;
                    seen[nSeen++] = b;
                    for (uint32_t k = g_.start[b]; k < g_.start[b + 1]; ++k) {
                        // The same float expression as the trees' L2 and the brute force.
                        const float dx = q[0] - points_[k].x, dy = q[1] - points_[k].y, dz = q[2] - points_[k].z;
                        c.add(dx * dx + dy * dy + dz * dz, k);
                    }
                }
    }

    uint64_t bytes() const override { return g_.start.size() * sizeof(uint32_t) + points_.size() * sizeof(Vec3); }

private:
    PhotonGridLayout g_;
    std::vector<Vec3> points_;
};

}  // namespace

std::unique_ptr<PhotonMap::Index> makeGridIndex(const std::vector<Photon>& photons, PhotonGridLayout layout) {
    return std::make_unique<GridIndex>(photons, std::move(layout));
}

}  // namespace tb
