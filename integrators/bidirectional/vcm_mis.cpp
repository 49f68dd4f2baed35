#include "integrators/bidirectional/vcm_mis.h"

#include <algorithm>

#include "core/lights/emission.h"
#include "core/lights/light_sampler.h"

namespace tb {

namespace {

// vc_k: the connection between subpath vertices k - 1 and k is a strategy.
bool connectionStrategy(const Subpath& path, bool lightSide, int k, const VcmMis& mis) {
    if (k == 0) return lightSide;  // the camera path reaching the luminaire (t = 0 never: a pinhole)
    // Light side: strategy s' = k, with t' >= 2 wherever a sum reads it; camera
    // side: s' = n - k >= 2 for every k a sum reads (vcm_mis.h), so 2 stands for it.
    const bool used = lightSide ? mis.connects(k, 2) : mis.connects(2, k);
    return used && !path.v[k - 1].delta && !path.v[k].delta;
}

// c^beta = (pS / pL[0])^beta for luminaire vertex x0 whose strategy s = 1 a light sampler chooses, else 1.
float strategy1Factor(const PathVertex& x0, const VcmMis& mis) {
    if (!(x0.pdfS1 >= 0) || !(x0.pdfFwd > 0)) return 1.0f;
    return mis.pw(x0.pdfS1 / x0.pdfFwd);
}

// vc_k as a weight: the flag, times c^beta on the light side at k = 1 and the
// count m^beta of the splats to the camera (t = 1) on the camera side at k = 1.
float connectionTerm(const Subpath& path, bool lightSide, int k, const VcmMis& mis) {
    if (!connectionStrategy(path, lightSide, k, mis)) return 0.0f;
    if (k == 1) return lightSide ? strategy1Factor(path.v[0], mis) : mis.pw(mis.splatPaths);
    return 1.0f;
}

// One step of the recursion: D_k from D_{k-1}, b[k-1] and f[k] (raw densities);
// vmEta: the merge's eta at vertex k, 0 where it is no strategy.
float misStep(float vc, float bPrev, float Dprev, float f, float vmEta, const VcmMis& mis) {
    const float pf = mis.pw(f);
    const float sum = pf > 0 ? (vc + mis.pw(bPrev) * Dprev) / pf : 0.0f;
    return sum + (vmEta > 0 ? mis.pw(vmEta) : 0.0f);
}

}  // namespace

bool cameraMergeStrategy(const Subpath& camera, int k, const VcmMis& mis) {
    if (!mis.merge() || k < 1 || camera.v[k].delta) return false;
    if (mis.firstHitOnly)
        for (int i = 1; i < k; ++i)
            if (!camera.v[i].delta) return false;
    return true;
}

void subpathMisSums(const Subpath& path, bool lightSide, const VcmMis& mis, float* D) {
    bool allDelta = true;  // camera vertices 1 .. k - 1
    for (int k = 0; k < path.size; ++k) {
        const PathVertex& v = path.v[k];
        const bool vm = mis.merge() && k >= 1 && !v.delta &&
                        (mis.firstHitOnly ? !lightSide && allDelta : true);
        if (k >= 1) allDelta = allDelta && v.delta;
        D[k] = misStep(connectionTerm(path, lightSide, k, mis), k >= 1 ? path.v[k - 1].pdfRev : 0.0f,
                       k >= 1 ? D[k - 1] : 0.0f, v.pdfFwd, vm ? mis.etaAt(v.inMedium()) : 0.0f, mis);
    }
}

float connectionMisWeight(const RenderContext& ctx, const Subpath& light, const float* DL, int s,
                          const Subpath& camera, const float* DC, int t, const VcmMis& mis) {
    const PathVertex& p = camera.v[t - 1];
    const PathVertex* pPrev = t >= 2 ? &camera.v[t - 2] : nullptr;
    float lightSide = 0, cameraSide = 0;
    // VC_1 with its own light point (n >= 3): its x_0 has density pS (vcm_mis.h).
    const bool s1Chosen = s == 1 && t >= 2 && light.v[0].pdfS1 >= 0;
    // Media: the connection's transmittance once; the subpaths' segments keep theirs (Tprev).
    const float Tc = s >= 1 ? segmentT(ctx, light.v[s - 1], p) : 1.0f;
    if (s >= 1) {
        const PathVertex& q = light.v[s - 1];
        const PathVertex* qPrev = s >= 2 ? &light.v[s - 2] : nullptr;
        const float pCq = pdfArea(ctx, p, pPrev, q, false, Tc);                          // pC[s-1]
        const float pCqPrev = qPrev ? pdfArea(ctx, q, &p, *qPrev, false, q.Tprev) : 0.0f;  // pC[s-2]
        const float vc = connectionTerm(light, true, s - 1, mis);
        // With firstHitOnly, q merges only as the eye's first hit (t = 1).
        const bool vm = mis.merge() && (!mis.firstHitOnly || t == 1) && s >= 2 && !q.delta;
        lightSide = mis.pw(pCq) * misStep(vc, pCqPrev, qPrev ? DL[s - 2] : 0.0f, s1Chosen ? q.pdfS1 : q.pdfFwd,
                                          vm ? mis.etaAt(q.inMedium()) : 0.0f, mis);
    }
    if (t >= 2) {
        // pL[s] and pL[s+1]; s = 0: p is the luminaire point (the emission densities).
        const float pLp = s >= 1       ? pdfArea(ctx, light.v[s - 1], s >= 2 ? &light.v[s - 2] : nullptr, p, false, Tc)
                          : mis.emission ? mis.emission->pdfA(p.prim)
                                         : ctx.scene.lightPdfA(p.prim);
        const float pLpPrev = s >= 1 ? pdfArea(ctx, p, &light.v[s - 1], *pPrev, false, p.Tprev)
                                     : pdfArea(ctx, p, nullptr, *pPrev, true, p.Tprev);
        // vc'_{t-1} is strategy (s + 1, t - 1): next-event estimation for s = 0, t >= 3.
        float vc = mis.connects(s + 1, t - 1) && !camera.v[t - 2].delta && !p.delta ? 1.0f : 0.0f;
        if (t == 2 && s >= 1) vc *= mis.pw(mis.splatPaths);  // strategy (s + 1, 1): m splats per camera path
        // s = 0: strategy 1 would choose x_0 by the light sampler at camera vertex t - 2.
        if (s == 0 && t >= 3 && vc > 0 && mis.lights && pLp > 0)
            vc = mis.pw(mis.lights->pdfA(pPrev->p, pPrev->ng, p.prim) / pLp);
        const bool vm = s >= 1 && cameraMergeStrategy(camera, t - 1, mis);  // not at the luminaire (s = 0)
        cameraSide = mis.pw(pLp) * misStep(vc, pLpPrev, DC[t - 2], p.pdfFwd, vm ? mis.etaAt(p.inMedium()) : 0.0f, mis);
        if (s1Chosen) cameraSide *= mis.pw(light.v[0].pdfFwd / light.v[0].pdfS1);
    }
    // t = 1, s >= 2: the splat is one of m per camera path, its density counted m times.
    if (t == 1 && s >= 2) lightSide /= mis.pw(mis.splatPaths);
    return weightFinite(1.0f / (1.0f + lightSide + cameraSide));
}

float mergeMisWeight(const PathVertex& lightPrev, const PathVertex& lightVertex, float DLprev,
                     const PathVertex& cameraPrev, const PathVertex& cameraVertex, float DCprev,
                     const RenderContext& ctx, const VcmMis& mis) {
    const float etaPw = mis.pw(mis.etaAt(lightVertex.inMedium()));
    const float pCprev = pdfArea(ctx, cameraVertex, &cameraPrev, lightPrev);  // pC[k-1]: camera's incoming direction
    const float pLprev = pdfArea(ctx, lightVertex, &lightPrev, cameraPrev);   // pL[k+1]: light's incoming direction
    // The merge vertex is never delta; at light vertex 1, vc_1 carries strategy 1's c^beta.
    // vc_k is strategy s' = k (k = 1 where lightPrev is the luminaire) with t' >= 2.
    const int sL = lightPrev.type == PathVertex::Type::Light ? 1 : 2;
    const float vcL = mis.connects(sL, 2) && !lightPrev.delta ? strategy1Factor(lightPrev, mis) : 0.0f;
    float vcC = mis.connects(2, 2) && !cameraPrev.delta ? 1.0f : 0.0f;  // strategy s' = k + 1 >= 2
    if (cameraPrev.type == PathVertex::Type::Camera) vcC *= mis.pw(mis.splatPaths);  // it is t' = 1: m splats
    const float fL = mis.pw(lightVertex.pdfFwd) * etaPw, fC = mis.pw(cameraVertex.pdfFwd) * etaPw;
    const float lightSide = fL > 0 ? (vcL + mis.pw(pCprev) * DLprev) / fL : 0.0f;
    const float cameraSide = fC > 0 ? (vcC + mis.pw(pLprev) * DCprev) / fC : 0.0f;
    return weightFinite(1.0f / (1.0f + lightSide + cameraSide));
}

float explicitMisWeight(const PathDensities& d, bool merge, int index, const VcmMis& mis, const float* scale) {
    const int n = d.n;
    // r[i] = p_i / p_index (connection densities), walking outward as misWeight does.
    double r[kMaxPathVertices];
    r[index] = 1;
    for (int i = index + 1; i < n; ++i) r[i] = d.pC[i - 1] > 0 ? r[i - 1] * d.pL[i - 1] / d.pC[i - 1] : 0.0;
    for (int i = index - 1; i >= 0; --i) r[i] = d.pL[i] > 0 ? r[i + 1] * d.pC[i] / d.pL[i] : 0.0;
    auto pw = [&mis](double x) { return mis.exponent == 1 ? x : x * x; };
    // Strategy 1 may choose vertex 0 by a light sampler: p_1 = c1 p^_1, c1 = pL0s1 / pL[0] (vcm_mis.h).
    const double c1 = d.pL0s1 >= 0 && d.pL[0] > 0 ? double(d.pL0s1) / d.pL[0] : 1.0;
    // Strategy n - 1 (t = 1; n >= 3) splats m light subpaths per camera path: p_{n-1} counted m times.
    const double m = n >= 3 ? double(mis.splatPaths) : 1.0;
    auto c = [scale, c1, m, n](int i) { return (scale ? double(scale[i]) : 1.0) * (i == 1 ? c1 : 1.0) * (i == n - 1 ? m : 1.0); };
    double corr[kMaxPathVertices];  // camis's c_i of the merges
    const bool correlated = mis.correlated();
    if (correlated) correlationRatios(d, mis, corr);
    auto cm = [&](int i) { return correlated ? corr[i] : 1.0; };
    bool deltaAfter = false;  // some vertex of x_{i+1} .. x_{n-2} is not delta
    double den = 0;
    for (int i = n - 1; i >= 0; --i) {
        if (strategyValid(d, i) && (i == 0 || mis.connects(i, n - i))) den += pw(c(i) * r[i]);
        const bool vm = mis.merge() && i >= 1 && i <= n - 2 && !d.delta[i] && !(mis.firstHitOnly && deltaAfter);
        if (vm) den += pw(r[i] * d.pL[i] * double(mis.etaAt(d.medium[i])) * cm(i));
        if (i <= n - 2 && i >= 1 && !d.delta[i]) deltaAfter = true;
    }
    const double num = merge ? pw(double(d.pL[index]) * mis.etaAt(d.medium[index]) * cm(index)) : pw(c(index));
    return den > 0 ? weightFinite(float(num / den)) : 0.0f;
}

void correlationRatios(const PathDensities& d, const VcmMis& mis, double* c) {
    const int n = d.n;
    std::fill(c, c + n, 1.0);
    const double N = mis.correlationPaths;
    if (!mis.correlated()) return;
    auto area = [&](int k) { return double(mis.etaAt(d.medium[k])) / N; };
    auto share = [&](double x, int k) { return d.delta[k] ? 1.0 : std::min(x, 1.0); };
    double light[kMaxPathVertices];
    light[0] = std::min(double(d.pL[0]) * area(0) * area(0), 1.0);
    for (int k = 1; k <= n - 2; ++k) light[k] = light[k - 1] * share(double(d.pL[k]) * area(k), k);
    double cam = 1;
    for (int i = n - 2; i >= 1; --i) {
        cam *= share(double(d.pC[i]) * area(i), i);
        if (i == n - 2 || (cam == 0 && light[i] == 0)) continue;
        c[i] = std::max(cam / (cam + light[i] - cam * light[i]), 1.0 / N);
    }
}

void vertex0Densities(const Subpath& light, int s, const Subpath& camera, int t, const VcmMis& mis, PathDensities& d) {
    if (s == 0 && mis.emission) d.pL[0] = mis.emission->pdfA(camera.v[t - 1].prim);
    if (s + t < 3) return;  // strategy 1 is then (1, 1): the light subpath's own vertex 0
    if (s >= 1) {
        d.pL0s1 = light.v[0].pdfS1;
        return;
    }
    if (!mis.lights) return;
    const PathVertex &x0 = camera.v[t - 1], &x1 = camera.v[t - 2];
    d.pL0s1 = mis.lights->pdfA(x1.p, x1.ng, x0.prim);
}

void mergeDensities(const RenderContext& ctx, const PathVertex* light, int k, const Subpath& camera, int j,
                    PathDensities& d) {
    const int n = k + j + 1;
    d.n = n;
    d.pL0s1 = light[0].pdfS1;
    for (int i = 0; i <= k; ++i)
        d.pL[i] = light[i].pdfFwd, d.pC[i] = light[i].pdfRev, d.delta[i] = light[i].delta, d.medium[i] = light[i].inMedium();
    for (int i = k + 1; i < n; ++i) {
        const PathVertex& p = camera.v[n - 1 - i];
        d.pC[i] = p.pdfFwd, d.pL[i] = p.pdfRev, d.delta[i] = p.delta, d.medium[i] = p.inMedium();
    }
    d.pC[k] = camera.v[j].pdfFwd;
    d.pC[k - 1] = pdfArea(ctx, camera.v[j], &camera.v[j - 1], light[k - 1]);
    d.pL[k + 1] = pdfArea(ctx, light[k], &light[k - 1], camera.v[j - 1]);
    d.pL[n - 1] = 0;  // the eye
}

}  // namespace tb
