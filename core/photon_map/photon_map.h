// Photon maps: photons stored at surface (later: volume) points and a k-d tree
// over their positions answering k-nearest and fixed-radius queries.
// FLANN's KDTreeSingleIndex (exact search) is the structure the design names;
// nanoflann (Debian's libnanoflann-dev) sits behind the same interface for
// comparison, and a hashed grid (photon_map_grid.cpp) for fixed-radius
// queries only. Neither library's headers leave photon_map*.cpp.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/util/math.h"

namespace tb {

// One stored photon: 32 bytes. For surface photons `n` is the geometric normal
// turned toward the side the photon arrived on; a volume photon would store its
// incident direction there instead.
struct Photon {
    Vec3 p;
    Vec3 n;
    float power = 0;       // flux (W) carried, one achromatic channel
    uint16_t bounces = 0;  // scattering events between the luminaire and p
    uint16_t flags = 0;    // kSpecularPath: every event so far was specular (L S* D)
    static constexpr uint16_t kSpecularPath = 1;
};

struct PhotonNeighbor {
    uint32_t index;
    float dist2;  // squared distance to the query
};

enum class PhotonIndexKind { Flann, Nanoflann, Grid };
PhotonIndexKind parsePhotonIndexKind(const std::string& s);  // "flann" | "nanoflann" | "grid"; throws otherwise
const char* photonIndexName(PhotonIndexKind k);

class PhotonMap {
public:
    explicit PhotonMap(PhotonIndexKind kind = PhotonIndexKind::Flann);
    ~PhotonMap();
    PhotonMap(PhotonMap&&) noexcept;
    PhotonMap& operator=(PhotonMap&&) noexcept;

    // Replaces the photons and builds the tree over their positions. The grid
    // needs the largest radius it will be asked for (the others ignore it).
    void build(std::vector<Photon> photons, float maxQueryRadius = 0);
    // The k nearest photons with dist2 < maxDist2, sorted by distance (ties by
    // index), into `out` (resized); exact.
    void knn(Vec3 q, int k, float maxDist2, std::vector<PhotonNeighbor>& out) const;
    // Every photon with dist2 < r2, in no particular order (the grid: r2 at
    // most the build's maxQueryRadius^2).
    void withinRadius(Vec3 q, float r2, std::vector<PhotonNeighbor>& out) const;

    const std::vector<Photon>& photons() const { return photons_; }
    size_t size() const { return photons_.size(); }
    bool empty() const { return photons_.empty(); }
    // Bytes held: photons plus the tree (nodes, permutation, reordered points).
    uint64_t bytes() const;
    double buildSeconds() const { return buildSeconds_; }
    PhotonIndexKind kind() const { return kind_; }

    struct Index;  // one per library, in photon_map*.cpp

private:
    PhotonIndexKind kind_;
    std::vector<Photon> photons_;
    std::unique_ptr<Index> index_;
    double buildSeconds_ = 0;
};

// The library-specific part (photon_map.cpp: FLANN; photon_map_nanoflann.cpp).
struct PhotonMap::Index {
    virtual ~Index() = default;
    virtual void knn(const float* q, int k, float maxDist2, std::vector<PhotonNeighbor>& out) const = 0;
    virtual void withinRadius(const float* q, float r2, std::vector<PhotonNeighbor>& out) const = 0;
    virtual uint64_t bytes() const = 0;
};
std::unique_ptr<PhotonMap::Index> makeFlannIndex(const std::vector<Photon>& photons);
std::unique_ptr<PhotonMap::Index> makeNanoflannIndex(const std::vector<Photon>& photons);
std::unique_ptr<PhotonMap::Index> makeGridIndex(const std::vector<Photon>& photons, float maxRadius);

// Exact reference search by brute force (tests, benchmarks), same conventions.
void knnBruteForce(const std::vector<Photon>& photons, Vec3 q, int k, float maxDist2, std::vector<PhotonNeighbor>& out);
void withinRadiusBruteForce(const std::vector<Photon>& photons, Vec3 q, float r2, std::vector<PhotonNeighbor>& out);

}  // namespace tb
