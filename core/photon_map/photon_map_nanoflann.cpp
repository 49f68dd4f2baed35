// nanoflann (Debian's libnanoflann-dev, header only) behind PhotonMap, for
// comparison with FLANN: the same exact k-d tree idea (leaf size 10) with the
// search templated on the result set instead of virtual calls, over a packed
// copy of the positions.
#include <nanoflann.hpp>

#include "core/photon_map/photon_map.h"
#include "core/photon_map/photon_result_set.h"

namespace tb {

namespace {

struct PackedPoints {
    std::vector<float> xyz;
    size_t kdtree_get_point_count() const { return xyz.size() / 3; }
    float kdtree_get_pt(uint32_t i, size_t d) const { return xyz[3 * size_t(i) + d]; }
    template <class Box>
    bool kdtree_get_bbox(Box&) const { return false; }
};

// nanoflann's result-set concept over our collectors.
struct NanoKnn {
    detail::KnnCollector c;
    bool full() const { return c.out.size() == c.k; }
    bool addPoint(float d2, uint32_t i) {
        c.add(d2, i);
        return true;
    }
    float worstDist() const { return c.worst(); }
};

struct NanoRadius {
    detail::RadiusCollector c;
    bool full() const { return true; }
    bool addPoint(float d2, uint32_t i) {
        c.add(d2, i);
        return true;
    }
    float worstDist() const { return c.r2; }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, PackedPoints, float, uint32_t>,
                                                 PackedPoints, 3, uint32_t>;

class NanoflannIndex final : public PhotonMap::Index {
public:
    explicit NanoflannIndex(const std::vector<Photon>& photons) {
        points_.xyz.resize(photons.size() * 3);
        for (size_t i = 0; i < photons.size(); ++i) {
            points_.xyz[3 * i] = photons[i].p.x, points_.xyz[3 * i + 1] = photons[i].p.y, points_.xyz[3 * i + 2] = photons[i].p.z;
        }
        tree_ = std::make_unique<Tree>(3, points_, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    }
    void knn(const float* q, int k, float maxDist2, std::vector<PhotonNeighbor>& out) const override {
        NanoKnn rs{detail::KnnCollector(out, k, maxDist2)};
        tree_->findNeighbors(rs, q, nanoflann::SearchParams(32, 0.0f, false));
        rs.c.finish();
    }
    void withinRadius(const float* q, float r2, std::vector<PhotonNeighbor>& out) const override {
        NanoRadius rs{detail::RadiusCollector(out, r2)};
        tree_->findNeighbors(rs, q, nanoflann::SearchParams(32, 0.0f, false));
    }
    uint64_t bytes() const override {
        return uint64_t(tree_->usedMemory(*tree_)) + points_.xyz.size() * sizeof(float);
    }

private:
    PackedPoints points_;
    std::unique_ptr<Tree> tree_;
};

}  // namespace

std::unique_ptr<PhotonMap::Index> makeNanoflannIndex(const std::vector<Photon>& photons) {
    return std::make_unique<NanoflannIndex>(photons);
}

}  // namespace tb
