// Multiple importance sampling over vertex connection and vertex merging
// (Georgiev, Krivanek, Davidovic and Slusallek 2012; the recursion of
// Georgiev's "Implementing Vertex Connection and Merging", 2012), written
// in the area densities the bidirectional subpaths already store.
//
// A path x_0 (luminaire) .. x_{n-1} (eye) has the connection strategies
// VC_s (s light vertices; s = 0 the camera path reaches the luminaire,
// s = n - 1 the light vertex splatted to the camera), of density
//   p_s = prod_{j<s} pL[j] prod_{j>=s} pC[j],
// and a merge VM_i at every interior non-delta vertex (1 <= i <= n - 2): the
// light subpath to x_i and the camera subpath to x_i meet within radius r,
//   p_VM,i = p_i pL[i] eta,   eta = N_VM pi r^2 / N_VC,
// with N_VM light paths per pass and N_VC = 1 (Georgiev et al., eq. 11); at
// a medium vertex, where pL[i] is a volume density (sigma_t T pdfW / d^2),
// the merge is a point-point one in 3-D and eta = N_VM (4/3) pi r_v^3 (Krivanek
// et al. 2014's point-point estimator), so eta below is the merge vertex's own.
// A strategy's weight is p^beta / sum over all strategies of p^beta
// (balance beta = 1, power beta = 2).
//
// The sums of the strategies on one side of a strategy, divided by the
// pdfs that depend on the other side, follow a recursion along each subpath
// that costs O(1) per vertex. With f[k] = v[k].pdfFwd and b[k] = v[k].pdfRev
// of either subpath (the light's pL and pC, the camera's pC and pL), all
// raised to beta:
//   D_k = (vc_k + b[k-1] D_{k-1}) / f[k] + eta [vm_k],
// where vc_k says whether the connection between subpath vertices k - 1 and
// k is a strategy (neither is delta; connections used; on the light side
// k = 0, the camera reaching the luminaire, always) and vm_k whether a merge
// at vertex k is (k >= 1, not delta, merging used). Then, for VC_s with
// light vertex q = x_{s-1} and camera vertex p = x_s,
//   1 / w = 1 + pC[s-1] ((vc_{s-1} + pC[s-2] D_{s-2}) / pL[s-1] + eta [vm_{s-1}])
//             + pL[s] ((vc'_{t-1} + pL[s+1] D'_{t-2}) / pC[s] + eta [vm'_{t-1}]),
// the four entries pL[s], pL[s+1], pC[s-1], pC[s-2] evaluated across the
// connection as connectionDensities does; for a merge of light vertex k
// with camera vertex j at x_k,
//   1 / w = 1 + (vc_k + pC[k-1] D_{k-1}) / (pL[k] eta)
//             + (vc'_j + pL[k+1] D'_{j-1}) / (pC[k] eta),
// pC[k-1] from the camera vertex's incoming direction and pL[k+1] from the
// light vertex's. Only D_{k-1} of the vertex before each endpoint enters, so
// every D is a property of its own subpath, computed once per subpath.
//
// Against the technical report (Georgiev, "Implementing Vertex Connection and
// Merging", 2012; equation numbers as SmallVCM's vertexcm.hxx cites them):
// the report carries three numbers per subpath vertex, dVCM, dVC and dVM,
// started by eqs. 31-33 and updated per scattering event by eqs. 34-36, and
// forms a connection's partial weights by eqs. 40-41, a merge's by eqs.
// 38-39, all summed by eq. 37, with eta_VCM of eq. 20 (our eta). It keeps
// solid-angle pdfs with the cosines and squared distances split off, so a
// connection or merge needs only the two vertices it joins. Here the pdfs are
// area densities, as the subpaths store them, and one number does:
//   vc_k / f[k]          is dVCM at vertex k (0 after a delta event: vc_k = 0)
//   eta [vm_k]           is the report's eta term in eqs. 40-41
//   b[k-1] D_{k-1}/f[k]  is dVC_k times the reverse pdf at k, eq. 40's third term
// so D_k is the bracket of eqs. 40-41, evaluated with the walk's own next
// vertex; the connection recomputes the reverse densities at s - 2 and t - 2
// (pC[s-2], pL[s+1]) from the stored vertices instead of keeping them split.
// dVM is not kept: where merging is on, the report's dVM recursion is its dVC
// recursion divided by eta, which the merge weight above applies once
// ((vc_k + pC[k-1] D_{k-1}) / (pL[k] eta) is eq. 38's sum of its dVCM and dVM
// terms); the flags vc_k and vm_k do what the report's zero weight factors
// do for bpm (no connections) and vc (no merges). bpm with next-event
// estimation (nee) keeps of the connections s = 1 with t >= 2 alone: on the
// light side vc_1 (the only light-side flag a sum ever reads with s' = 1 has
// t' >= 2), in a merge at light vertex 1 its vc_k, and for VC_0 its s' = 1
// term vc'_{t-1}; every other camera-side flag is a strategy s' >= 2. One
// rule says which connections are strategies: VcmMis::connects(s, t).
//
// A light sampler for s = 1 (bdpt's: VcmMis::lights). Strategy VC_1 of a path
// of n >= 3 vertices then takes a fresh x_0, chosen by the light sampler at
// x_1 with area density pS = lights.pdfA(x_1, x_0), while VC_s (s >= 2) and
// every merge take x_0 from the light subpath, density pL[0] (the emission
// distribution's, VcmMis::emission); VC_0 has no pL[0]. So
//   p_1 = c p^_1,   c = pS / pL[0],
// p^ the product above, every other density unchanged. The s' = 1 term of
// any light-side sum is c^beta times its old one, and c depends on light
// vertices 0 and 1 only (pS kept in x_0's PathVertex::pdfS1): it replaces the
// flag vc_1 of the light subpath,
//   D_1 = (c^beta + pC[0] D_0) / pL[1] + eta [vm_1],
// and the vc_1 that connection s = 2 (its vc_{s-1}) and a merge at light
// vertex 1 (its vc_k) read directly. VC_1's own weight is relative to p_1:
//   1 / w = 1 + pC[0] / pS + (pL[0] / pS) pL[1] ((vc'_{t-1} + pL[2] D'_{t-2}) / pC[1] + eta [vm'_{t-1}]),
// that is its light vertex's pdfFwd is pS and its camera-side sum is scaled
// by (pL[0] / pS)^beta. VC_0 (camera vertex x_0 on a luminaire, t >= 3):
// its s' = 1 term vc'_{t-1} = pL[0] / pC[0] (relative to p_0) becomes
// pS / pC[0], pS = lights.pdfA(x_1, x_0) from camera vertex x_1:
//   1 / w = 1 + pL[0] ((c vc'_{t-1} + pL[1] D'_{t-2}) / pC[0]),
// the s' >= 2 terms in D' as before. (Each density above raised to beta.)
// explicitMisWeight multiplies connection 1's density by c
// (PathDensities::pL0s1 = pS), as bdpt's misWeight does.
#pragma once

#include "integrators/bidirectional/subpath.h"

namespace tb {

class EmissionDistribution;
class LightSampler;

struct VcmMis {
    float exponent = 1;    // 1 balance, 2 power
    float eta = 0;         // N_VM pi r^2 (merging off: 0)
    // At medium vertices a merge is a point-point merge in 3-D: eta = N_VM (4/3) pi r_v^3
    // (the volume the light vertex must fall in), with its own radius r_v.
    float etaVolume = 0;
    float etaAt(bool inMedium) const { return inMedium ? etaVolume : eta; }
    bool connect = true;   // the connection strategies beside s = 0 and s = 1 (t >= 2) (bpm: false)
    // Strategy s = 1 with t >= 2, next-event estimation (bpm: its nee key; with connect, always).
    bool nee = true;
    // Whether connection (s, t), s >= 1, is a strategy (before the delta test):
    // the one rule every weight, the camera walk and the strategy images read.
    bool connects(int s, int t) const { return connect || (nee && s == 1 && t >= 2); }
    // Whether any strategy connects to a luminaire point from a surface (a light sampler is used).
    bool anyConnection() const { return connect || nee; }
    // Strategy s = 1 (paths of n >= 3 vertices) chooses its luminaire point by
    // this light sampler at x_1 (null: s = 1 uses the light subpath's x_0).
    const LightSampler* lights = nullptr;
    // pL[0] of s = 0, where the camera path reaches a luminaire: the light
    // subpaths' emission distribution (null: by power, Scene::lightPdfA).
    const EmissionDistribution* emission = nullptr;
    // Merges only at the camera subpath's first non-delta vertex (the visible
    // point, as photon mapping gathers): a merge at x_i is then a strategy
    // only where x_{i+1} .. x_{n-2} are all delta: on the light side of a
    // connection only at its light vertex when t = 1, and never beside another merge.
    bool firstHitOnly = false;
    // Correlation-aware merges (camis; Grittmann, Georgiev and Slusallek 2021,
    // "Correlation-aware multiple importance sampling for bidirectional
    // rendering algorithms"): N, the light paths of a pass, which every
    // pixel's merges share (0: off). A merge at x_i is weighed as if it drew
    // c_i N independent light paths, c_i from correlationRatios; the explicit
    // form only (vcm computes every weight in it when this is on).
    float correlationPaths = 0;
    // camis applies (it is on and this pixel merges): the explicit form then weighs every strategy.
    bool correlated() const { return correlationPaths > 0 && merge(); }
    // Splats to the camera (strategies t = 1 of n >= 3 vertices) per camera
    // path: m with vcm's light_subpaths = m, so many light subpaths per pixel
    // and pass (each splat's estimate divided by m); eta carries K = m N. The
    // connections (t >= 2) and the (1, 1) splat keep one light subpath each.
    float splatPaths = 1;
    bool merge() const { return eta > 0; }
    float pw(float x) const { return exponent == 1 ? x : x * x; }
};

// Whether camera vertex k may merge under `mis` (1 <= k, not delta, and with
// firstHitOnly every vertex 1 .. k - 1 delta).
bool cameraMergeStrategy(const Subpath& camera, int k, const VcmMis& mis);

// D_k for k = 0 .. path.size - 1 (the last is never needed); `lightSide`
// says which subpath this is (the light subpath's vertex 0 is the luminaire;
// with its pdfS1 >= 0, vc_1 = c^beta).
void subpathMisSums(const Subpath& path, bool lightSide, const VcmMis& mis, float* D);

// Weight of connection (s, t) (s = 0: camera vertex t - 1 is on a luminaire;
// t = 1: light vertex s - 1 seen by the camera); DL, DC from subpathMisSums.
// s = 1, t >= 2: `light` is the one luminaire point, pdfS1 its light-sampler
// density (or -1: the light subpath's own x_0, by the emission distribution).
float connectionMisWeight(const RenderContext& ctx, const Subpath& light, const float* DL, int s,
                          const Subpath& camera, const float* DC, int t, const VcmMis& mis);

// Weight of merging light vertex k (lightPrev = vertex k - 1, DLprev = D_{k-1})
// with camera vertex j >= 1 (cameraPrev = vertex j - 1, DCprev = D'_{j-1}).
float mergeMisWeight(const PathVertex& lightPrev, const PathVertex& lightVertex, float DLprev,
                     const PathVertex& cameraPrev, const PathVertex& cameraVertex, float DCprev,
                     const RenderContext& ctx, const VcmMis& mis);

// The same weights from a whole path's densities in O(n), the form bdpt's
// misWeight takes: what vcm uses with variance-aware MIS (vmis=true), whose
// scales depend on the pixel and the path's length and so cannot enter a
// per-subpath sum. Connection s's density is multiplied by scale[s]
// (variance_mis.h; nullptr: 1), merges' by 1. The strategy is the merge at
// vertex `index` if `merge`, else the connection s = index.
float explicitMisWeight(const PathDensities& d, bool merge, int index, const VcmMis& mis, const float* scale);

// camis's c_i for a merge at each vertex x_i of the path (c[i], i < d.n; 1
// where mis.correlationPaths = 0). A merge's kernel covers A_k = eta_k / N
// around x_k (pi r^2 on a surface, (4/3) pi r_v^3 at a medium vertex); the
// chance that another camera path comes within it of each of x_i .. x_{n-2}
// (its vertices from the visible point to x_i) is about
//   cam_i = prod_{k=i}^{n-2} min(pC_k A_k, 1),
// and that another light path comes within it of x_0 .. x_i
//   light_i = min(pL_0 A_0^2, 1) prod_{k=1}^{i} min(pL_k A_k, 1)
// (x_0's A squared for its emitted direction, as the authors' code does;
// delta vertices count 1: a path that shares the vertex before shares them).
// Light paths merged at x_i by many pixels are correlated when light_i is the
// larger: c_i = max(cam_i / (cam_i + light_i - cam_i light_i), 1 / N). The
// visible point's merges (i = n - 2) are not correlated: c = 1.
void correlationRatios(const PathDensities& d, const VcmMis& mis, double* c);

// Vertex 0's densities under `mis`'s light choices, after connectionDensities
// of (s, t): pL[0] of s = 0 from mis.emission, and PathDensities::pL0s1 (the
// light sampler's, strategy 1) where the path has n >= 3 vertices: x_0's
// pdfS1 for s >= 1, the light sampler at camera vertex t - 2 for s = 0.
void vertex0Densities(const Subpath& light, int s, const Subpath& camera, int t, const VcmMis& mis, PathDensities& d);

// Densities of the path that merging light vertex k (light[0..k]) with camera
// vertex j forms: the stored ones, with pC[k] the camera vertex's own, pC[k-1]
// from the camera's incoming direction and pL[k+1] from the light's; pL0s1
// from light[0].pdfS1.
void mergeDensities(const RenderContext& ctx, const PathVertex* light, int k, const Subpath& camera, int j,
                    PathDensities& d);

}  // namespace tb
