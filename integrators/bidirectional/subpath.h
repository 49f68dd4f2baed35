// Path vertices, camera and light subpaths and the bidirectional estimator
// pieces that bdpt, lt, bpm and vcm share. The subpaths start at the camera or
// at sampleEmittedRay (core/lights/emitted_ray.h) and walk by
// core/render/random_walk.h, the photon tracer's walk.
//
// Densities (Veach 1997, ch. 10): every vertex stores pdfFwd, the area density
// with which its own subpath generated it, and pdfRev, the area density with
// which the other direction would generate it. Both are evaluated from vertex
// positions (pdfArea), so a path's MIS weights depend on its vertices only. Delta scattering (mirror,
// glass) stores its discrete lobe probability as a solid-angle "pdf"; the
// implicit Dirac factors cancel in every ratio between valid strategies, and
// strategies that would connect at a delta vertex are excluded.
//
// Media (Veach 1997, sec. 8.3's path integral with volume vertices; pbrt-v3's
// bdpt): a subpath flies each segment by delta tracking (core/scene/medium.h)
// and may scatter at a medium vertex (no normal, Henyey-Greenstein phase);
// its beta takes the albedo there (the collision density T sigma_t against
// the path's T sigma_s). In the densities, generating a medium vertex costs
// sigma_t(x) where a surface has |cos|, and every segment through a medium
// is multiplied by transmittanceApprox, the deterministic mean-cell
// transmittance (the true T is unknown in a heterogeneous medium; the
// weights need one function of the vertices, and every strategy then sums
// to one). Connections multiply by a ratio-tracked transmittance estimate.
//
// A full path of n vertices is indexed 0 (on a luminaire) .. n-1 (the eye).
// Strategy s takes vertices 0..s-1 from the light subpath and s..n-1 from the
// camera subpath (t = n - s); p_{s+1} / p_s = pL[s] / pC[s].
#pragma once

#include <array>
#include <cmath>

#include "core/scene/bsdf.h"
#include "core/scene/camera.h"
#include "core/render/integrator.h"
#include "core/scene/scene.h"

namespace tb {

inline constexpr int kMaxPathVertices = 66;  // --max-bounces up to 64

struct PathVertex {
    enum class Type : uint8_t { Camera, Light, Surface, Medium } type = Type::Surface;
    Vec3 p, ng;         // ng = 0 at a medium vertex
    Vec3 wo;            // unit direction toward the previous vertex (surfaces)
    float beta = 0;     // throughput of the subpath up to, not including, this vertex's scattering
    float pdfFwd = 0;   // area density from its own subpath
    float pdfRev = 0;   // area density from the other direction
    int prim = -1;
    bool delta = false;
    // Light endpoints where a light sampler chooses strategy s = 1's vertex 0
    // (vcm): its area density from the path's vertex 1; -1: s = 1 uses pdfFwd.
    float pdfS1 = -1;
    const Material* material = nullptr;  // surfaces and luminaires
    const Medium* medium = nullptr;      // medium vertices: the medium, and sigma_t at p
    float sigmaT = 0;
    // Scenes with media: transmittanceApprox between this vertex and the one
    // before it in its own subpath, kept so that the densities reuse it.
    float Tprev = 1;
    bool inMedium() const { return type == Type::Medium; }
};

struct Subpath {
    std::array<PathVertex, kMaxPathVertices> v;
    int size = 0;
};

// Camera subpath through raster point (x, y) with at most maxVertices vertices.
void cameraSubpath(const RenderContext& ctx, float x, float y, Sampler& sampler, int maxVertices, bool specular, Subpath& out);
// Light subpath: luminaire chosen by power (or by `emission`, see
// core/lights/emission.h), point by area, cosine direction (sampleEmittedRay).
class EmissionDistribution;
void lightSubpath(const RenderContext& ctx, Sampler& sampler, int maxVertices, bool specular, Subpath& out,
                  const EmissionDistribution* emission = nullptr);

// Area density with which vertex `v` (reached from `prev`, which may be null
// for endpoints) generates `next`. Endpoints: the camera's image pdf, a
// luminaire's cosine emission. Delta surfaces: the discrete lobe probability.
// `T`: the segment's transmittanceApprox where the caller has it (a stored
// Tprev, or one connection's), -1: computed here.
float pdfArea(const RenderContext& ctx, const PathVertex& v, const PathVertex* prev, const PathVertex& next,
              bool vIsLightEndpoint = false, float T = -1);
// transmittanceApprox between two vertices (1 without media).
float segmentT(const RenderContext& ctx, const PathVertex& a, const PathVertex& b);

// Densities of a full path formed by strategy (s, t), from the stored subpath
// values with the four entries around the connection recomputed.
struct PathDensities {
    std::array<float, kMaxPathVertices> pL{}, pC{};
    std::array<bool, kMaxPathVertices> delta{};
    std::array<bool, kMaxPathVertices> medium{};  // vertex i is a medium vertex (vcm: its merges' eta)
    int n = 0;
    // Density of vertex 0 under strategy s = 1 where a light sampler chooses
    // it from vertex 1 (BDPT with a spatial light sampler); pL[0] stays the
    // emission density of s >= 2. Negative: strategy 1 uses pL[0] too.
    float pL0s1 = -1;
};
void connectionDensities(const RenderContext& ctx, const Subpath& light, int s, const Subpath& camera, int t,
                         PathDensities& out);
// The same densities computed from scratch along the vertex chain (tests, debugging).
void recomputeDensities(const RenderContext& ctx, const Subpath& light, int s, const Subpath& camera, int t,
                        PathDensities& out);

// Weight of strategy s among all valid strategies of the path: balance
// (exponent 1) or power (exponent 2) heuristic, Veach 1997 eq. 10.9 / 9.13.
// `scale` (variance_mis.h), if given, multiplies strategy i's density by scale[i].
float misWeight(const PathDensities& d, int s, float exponent, const float* scale = nullptr);
// A weight that is not finite becomes 0. A path with two coincident vertices
// (a medium collision closer to the last vertex than float spacing resolves:
// about one in 1e7 collisions) has densities 0 / 0 and 1 / 0 where its
// segment has no direction; its strategies that meet them get weight 0, so
// such a path is dropped rather than a NaN reaching the image.
inline float weightFinite(float w) { return std::isfinite(w) ? w : 0.0f; }
bool strategyValid(const PathDensities& d, int i);

// Unweighted contribution of strategy (s, t), t >= 2; the caller has checked
// validity. Includes the visibility test for s >= 1 and, in scenes with
// media, the connection's ratio-tracked transmittance, drawn from `rng`.
float connectContribution(const RenderContext& ctx, const Subpath& light, int s, const Subpath& camera, int t,
                          Rng* rng = nullptr);

// Strategy s = 1 with a luminaire point of its own, `lp`, chosen by a light
// sampler at the camera vertex (bdpt and vcm with light_sampler): `out`
// becomes that one vertex, beta = Le / pdfA, pdfS1 = lp.pdfA (strategy 1's
// density) and pdfFwd = emissionPdfA (pL[0] of the other strategies).
void lightVertexFromSampler(const RenderContext& ctx, const LightPoint& lp, float emissionPdfA, Subpath& out);

// Strategy (s >= 1, t = 1): light vertex s-1 seen by the camera.
struct CameraSplat {
    float x = 0, y = 0, value = 0;
};
CameraSplat connectToCamera(const RenderContext& ctx, const Subpath& light, int s, Rng* rng = nullptr);

// The scattering density of vertex v toward unit direction w (v reached from
// prev): f of its BSDF or phase function, with no cosine (importance or
// radiance by mode). Luminaire endpoints: 1 on their front side.
float vertexScatter(const PathVertex& v, Vec3 w, TransportMode mode, bool isLightEndpoint);
// |cos| at a surface vertex toward w; 1 at a medium vertex.
inline float vertexCos(const PathVertex& v, Vec3 w) { return v.inMedium() ? 1.0f : std::fabs(dot(v.ng, w)); }

}  // namespace tb
