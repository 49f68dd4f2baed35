// The k-nearest collector both tree libraries fill during a search (internal
// to photon_map*.cpp): a bounded max-heap on distance in the caller's buffer,
// so a query allocates nothing. worstDist() is maxDist2 until k are held, then
// the k-th distance, which is what prunes the tree walk.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

#include "core/photon_map/photon_map.h"

namespace tb::detail {

struct KnnCollector {
    std::vector<PhotonNeighbor>& out;
    size_t k;
    float maxDist2;
    KnnCollector(std::vector<PhotonNeighbor>& o, int k_, float maxDist2_) : out(o), k(size_t(k_)), maxDist2(maxDist2_) {
        out.clear();
        if (out.capacity() < k) out.reserve(k);
    }
    // A function object (not a function pointer) so that the heap operations inline it.
    struct Farther {
        bool operator()(const PhotonNeighbor& a, const PhotonNeighbor& b) const {
            return a.dist2 < b.dist2 || (a.dist2 == b.dist2 && a.index < b.index);
        }
    };
    static constexpr Farther farther{};
    float worst() const { return out.size() < k ? maxDist2 : out.front().dist2; }
    void add(float d2, size_t i) {
        if (k == 0 || d2 >= worst()) return;
        if (out.size() == k) {
            std::pop_heap(out.begin(), out.end(), farther);
            out.back() = {uint32_t(i), d2};
        } else {
            out.push_back({uint32_t(i), d2});
        }
        std::push_heap(out.begin(), out.end(), farther);
    }
    void finish() { std::sort_heap(out.begin(), out.end(), farther); }
};

struct RadiusCollector {
    std::vector<PhotonNeighbor>& out;
    float r2;
    RadiusCollector(std::vector<PhotonNeighbor>& o, float r2_) : out(o), r2(r2_) { out.clear(); }
    void add(float d2, size_t i) {
        if (d2 < r2) out.push_back({uint32_t(i), d2});
    }
};

}  // namespace tb::detail
