// Light selection at a shading point, for next-event estimation and for
// BDPT's s = 1 strategy: which luminaire to sample, and the probability of
// that choice (needed by MIS wherever the same light point can be reached by
// another strategy).
//
//   power    by emitted power Le pi A, independent of the point (the scene's
//            own distribution: Scene::sampleLightPoint, bit for bit)
//   uniform  1 / N
//   spatial  a grid of per-cell distributions from the tree's importance and
//            shadow rays, built lazily (core/lights/light_cache.h)
//   tree     a light BVH: at every node, descend into a child with
//            probability proportional to its importance at (p, n), from
//            power, distance and orientation bounds (Conty Estevez and Kulla
//            2018, "Importance Sampling of Many Lights with Adaptive Tree
//            Splitting"; the importance of pbrt-v4's LightBounds and the
//            traversal of its BVHLightSampler).
//
// pmf(p, n, light) repeats the traversal along the light's path from the
// root with the same float arithmetic, so it equals the probability sample()
// uses. Traversal takes two levels per step: a block holds a node's two
// children and their (up to) four children in SIMD lanes, whose importances
// one branch-free 4-wide kernel evaluates (no trigonometry and one division
// per lane: the cosines of the angle differences from dot products and the
// identity cos(a - b) = cos a cos b + sin a sin b, each angle's cosine and
// sine scaled by the distance, the clamps of pbrt-v4's LightBounds::Importance). The
// probabilities are those of the binary tree, descended one level at a time. A zero importance is returned only where the bounds prove that no
// light in the node emits toward p (front-face emitters); the estimators stay
// unbiased anyway because MIS gives such points to the other strategies.
// Deterministic (the build sorts by centroid, ties by index) and read-only
// after construction, so thread-safe.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/render/params.h"
#include "core/scene/scene.h"

namespace tb {

class SpatialLightCache;

enum class LightSamplerKind : uint8_t { Power, Uniform, Tree, Spatial };

// "power", "uniform", "tree" or "spatial"; anything else throws ParamError naming `param`.
LightSamplerKind parseLightSamplerKind(const std::string& value, const std::string& param);
// The `light_sampler` parameter of every integrator that samples lights: one
// spec and one help text, and its value read from validated parameters.
ParamSpec lightSamplerParam();
LightSamplerKind lightSamplerFrom(const ParamMap& params);
const char* lightSamplerName(LightSamplerKind kind);

// Bounds of a set of luminaires (pbrt-v4 LightBounds): box of their points,
// total power, a cone of normals (axis w, half-angle theta_o) and the
// emission half-angle theta_e around each normal (pi / 2: Lambertian).
struct LightBounds {
    Vec3 bmin{INFINITY, INFINITY, INFINITY}, bmax{-INFINITY, -INFINITY, -INFINITY};
    Vec3 w{0, 0, 1};
    float phi = 0;
    float cosThetaO = 1;
    float cosThetaE = 0;
};
LightBounds lightBounds(const Primitive& prim);  // one luminaire
LightBounds unionBounds(const LightBounds& a, const LightBounds& b);
// Importance of the bounded lights at point p with surface normal n (n = 0:
// no surface, as in a medium). pbrt-v4 LightBounds::Importance.
float lightImportance(const LightBounds& b, Vec3 p, Vec3 n);

struct LightChoice {
    int light = -1;  // Scene light index (Scene::lightPrim), -1: none
    float pmf = 0;
};

class LightSampler {
public:
    // One-light scenes always get `power` (nothing to choose: bit-identical);
    // `spatial` with more than SpatialLightCache::kMaxLights lights gets `tree`.
    LightSampler(const Scene& scene, LightSamplerKind kind);
    ~LightSampler();
    LightSampler(const LightSampler&) = delete;
    LightSampler& operator=(const LightSampler&) = delete;

    LightSamplerKind kind() const { return kind_; }
    LightChoice sample(Vec3 p, Vec3 n, float u) const;
    float pmf(Vec3 p, Vec3 n, int light) const;

    // A point on the chosen luminaire, area density pdfA including the pmf.
    LightPoint sampleLightPoint(Vec3 p, Vec3 n, float uLight, Vec2 u) const {
        if (kind_ == LightSamplerKind::Power) return scene_.sampleLightPoint(uLight, u);
        return sampleLightPointAt(p, n, uLight, u);
    }
    // Density of light point on primitive `prim` chosen from (p, n); 0 if not a light.
    float pdfA(Vec3 p, Vec3 n, int prim) const {
        if (kind_ == LightSamplerKind::Power) return scene_.lightPdfA(prim);
        const int li = scene_.lightIndex(prim);
        return li < 0 ? 0.0f : pmf(p, n, li) / scene_.primitive(prim).area;
    }

    // Build facts for the run report.
    double buildSeconds() const { return buildSeconds_; }
    uint64_t memoryBytes() const;
    int nodeCount() const { return nodeCount_; }
    int depth() const { return depth_; }
    // " light-sampler(NAME)" for the run report's effects, "" with one light (nothing chosen).
    std::string effect() const;
    // spatial only (else null): cells built so far and their build time.
    const SpatialLightCache* cache() const { return cache_.get(); }

    struct Importance {
        float num = 0, d2 = 1;
    };
    // LightBounds in the form traversal reads: centre, bounding-sphere radius,
    // the distance clamp, and the cone's sine precomputed.
    struct NodeBounds {
        Vec3 pc, w;
        float r = 0, d2min = 0, phi = 0, cosThetaO = 1, sinThetaO = 0, cosThetaE = 0;
        static NodeBounds from(const LightBounds& b);
        // Importance as num / d2, so that two children compare without a division each.
        // The scalar reference (pbrt-v4's formulas); traversal uses importanceBlock.
        Importance importanceRatio(Vec3 p, Vec3 n) const;
    };

    // Eight NodeBounds in structure-of-arrays form (two 4-wide halves):
    // lanes 0, 1 the children A, B of a node, lanes 2, 3 the children of A,
    // lanes 4, 5 those of B; lanes without a node have phi = 0 (importance 0).
    struct alignas(16) Block {
        static constexpr int kLanes = 8;
        float pcx[kLanes], pcy[kLanes], pcz[kLanes], wx[kLanes], wy[kLanes], wz[kLanes];
        float r[kLanes], d2min[kLanes], phi[kLanes], cosThetaO[kLanes], sinThetaO[kLanes], cosThetaE[kLanes];
        // Per lane 0-5: < 0 a leaf, light -1 - next; else lanes 2-5: the block of that
        // node, lanes 0, 1: 0 (its children are lanes 2, 3 or 4, 5 of this block).
        int next[6];
        void set(int lane, const NodeBounds& b);
        static Block empty();  // every lane without a node (phi = 0)
    };
    // Importances (num / d2, as importanceRatio) of a block's eight lanes at (p, n).
    static void importanceBlock(const Block& b, Vec3 p, Vec3 n, float num[Block::kLanes], float d2[Block::kLanes]);

private:
    struct Node {
        NodeBounds bounds;
        int index = -1;  // leaf: light index; interior: second child (first is this + 1)
        bool leaf = false;
    };
    int build(std::vector<Node>& nodes, std::vector<int>& lights, int begin, int end,
              const std::vector<LightBounds>& lb, uint64_t trail, int depth);
    int buildBlock(const std::vector<Node>& nodes, int node);
    LightPoint sampleLightPointAt(Vec3 p, Vec3 n, float uLight, Vec2 u) const;

    const Scene& scene_;
    LightSamplerKind kind_;
    std::unique_ptr<SpatialLightCache> cache_;  // spatial
    std::vector<Block> blocks_;  // blocks_[0]: the root's
    int nodeCount_ = 0;
    std::vector<uint64_t> trail_;  // per light: bit k = branch taken at depth k (1 = second child)
    int depth_ = 0;
    double buildSeconds_ = 0;
};

}  // namespace tb
