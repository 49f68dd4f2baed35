// Directly seen emission: how bdpt and lt weigh the two strategies that
// sample a two-vertex path x0 x1 (x0 on a luminaire, x1 the eye):
// (s = 0, t = 2), the camera ray that hits x0, and (s = 1, t = 1), the light
// point x0 splatted to the film. Every mode gives the two weights of each path
// a sum of one, so each is unbiased; they differ in variance only.
//
//   veach      Veach's full set (1997, ch. 10): misWeight over both, with the
//              integrator's heuristic exponent.
//   camera     (0, 2) alone; (1, 1) is not used (pbrt-v3's BDPT).
//   light      (1, 1) alone (the light tracer's choice).
//   footprint  inverse-variance weights from a model of the pixel, below.
//
// The footprint model. With lambda = pL[0] / pC[0] and the camera's density
// normalised over the whole film (camera.h: pC[0] = 1 / (W H A_j) for a pixel j
// whose footprint on the luminaire has area A_j), lambda is the expected number
// of (1, 1) splats landing in pixel j per pass: W H light paths, each landing
// there with probability pL[0] A_j. Per pass, the camera strategy takes one
// point of the pixel, of value Le(x): variance sigma_j^2 = m2 - m1^2, with m1,
// m2 the first two moments of the radiance seen directly over the pixel. The
// splats are a compound Poisson sum of mean m1, each of value ~ Le / lambda:
// variance m2 / lambda (no -m1^2 term: their number is random). Weights
// constant over the pixel that minimise the variance of the sum are the
// inverse-variance weights
//   w(1,1) = sigma^2 / (sigma^2 + m2 / lambda) = lambda / (lambda + kappa_j),
//   w(0,2) = kappa_j / (lambda + kappa_j),   kappa_j = m2 / (m2 - m1^2) >= 1:
// the balance heuristic with the camera's density scaled by kappa_j. A pixel
// that sees one luminaire throughout has kappa = inf: the camera strategy alone,
// exact there (pbrt's choice). An antialiased edge of coverage c has
// kappa = 1 / (1 - c), the balance heuristic as c -> 0, which is what keeps a
// small fixture's edge clean (Veach's choice). The balance heuristic itself
// misses the -m1^2 term of the camera side, one sample per pixel: that is the
// (1 / min n_i - 1 / sum n_i) mu^2 of Veach's bound (1997, thm. 9.2).
// kappa_j depends only on the pixel, which the path determines, so the two
// weights of every path still sum to one. m1 and m2 come from probe rays
// through each pixel (a 3 x 3 grid, 8 x 8 where those disagree), traced once per
// render inside the first pass (timed with the run).
//
// The weights of each mode, for the two strategies of a two-vertex path:
//
//   emission=   (0, 2) camera ray               (1, 1) light point splatted
//   veach       misWeight over both             the same
//   camera      1                               0, not traced
//   light       0, not traced                   1
//   footprint   kappa_j / (lambda + kappa_j)    lambda / (lambda + kappa_j);
//                                               not traced where that is 0
//
// Paths of three or more vertices are left to the `mis` heuristic (and to
// `vmis`, variance_mis.h). Why neither heuristic suffices here: on a large
// luminaire (scene1's and scene2's ceiling) Veach's weights hand most of the
// path to the splats and their counting noise; on the 0.1 m fixture seen
// edge-on (scene4, scene7) the splats are what keep its antialiased edge
// clean. footprint takes the camera ray inside a luminaire's image and the
// balance heuristic's mix on its edges.
//
// mis_test checks that the two weights sum to one for every mode and any
// kappa, that footprint gives lambda / (lambda + kappa) with
// kappa = 1 / (1 - c) for coverage c, and that lambda = pL[0] / pC[0] is the
// expected number of splats landing in the pixel per pass (counted on a
// scene1 ceiling pixel and on scene4's fixture).
//
// Cost of the probe: 9 to 64 rays per pixel, about 0.02-0.06 s at 160x120,
// once per render, inside the first pass and timed with the run.
//
// lt: emission=light (its default) is the pure light tracer, t = 1 only. The
// other modes add one camera ray per sample, weighted against the (1, 1)
// splat as above (veach: the power heuristic over the two). That ray also
// finds luminaires seen through mirrors and glass next to the eye (L S+ E
// paths, which no splat samples: weight 1).
#pragma once

#include <string>
#include <vector>

#include "core/scene/camera.h"
#include "core/scene/scene.h"
#include "integrators/bidirectional/subpath.h"

namespace tb {

enum class EmissionMode { Veach, Camera, Light, Footprint };

// "veach", "camera", "light", "footprint"; anything else is a ParamError
// naming `key` and the valid values.
EmissionMode parseEmissionMode(const std::string& value, const std::string& key);
const char* emissionModeName(EmissionMode m);

// Per-pixel kappa_j of the footprint model for one camera.
class EmissionFootprint {
public:
    // Probes every pixel; parallel over rows (inside the caller's task arena).
    void build(const Scene& scene, const Camera& camera);
    bool builtFor(const Camera& camera) const { return width_ == camera.width() && height_ == camera.height(); }
    // kappa_j of the pixel containing raster point (x, y); inf: camera alone.
    float kappa(float x, float y) const;
    // Whether a luminaire point p, splatted by (1, 1), lands where kappa = inf
    // (its weight 0: callers skip tracing it). Throws unless built for `camera`.
    bool cameraOnlyAt(const Camera& camera, Vec3 p) const;
    // Facts for the run's report.
    int pixelsCameraOnly() const { return cameraOnly_; }  // kappa = inf
    int pixelsMixed() const { return mixed_; }            // 1 < kappa < inf: an edge
    uint64_t probeRays() const { return probeRays_; }
    double buildSeconds() const { return seconds_; }
    // The table's figures under "footprint_*" keys (bdpt and lt report it alike).
    void report(IntegratorStats& st) const {
        st.numbers["footprint_pixels_camera_only"] = pixelsCameraOnly();
        st.numbers["footprint_pixels_edge"] = pixelsMixed();
        st.numbers["footprint_probe_rays"] = double(probeRays());
        st.numbers["footprint_probe_s"] = buildSeconds();
    }
    static uint64_t bytesFor(int width, int height) { return uint64_t(width) * uint64_t(height) * sizeof(float); }

private:
    int width_ = 0, height_ = 0;
    std::vector<float> kappa_;
    int cameraOnly_ = 0, mixed_ = 0;
    uint64_t probeRays_ = 0;
    double seconds_ = 0;
};

// kappa = m2 / (m2 - m1^2) from the moments of the radiance seen over a pixel:
// inf where it does not vary (and is > 0), 1 where no emission is seen.
float footprintKappa(double m1, double m2);

// Weight of strategy s (0 or 1) of a two-vertex path with densities d (only
// pL[0] and pC[0] are read, except by veach, which uses misWeight). `kappa` is
// the footprint model's value for the path's pixel (read by footprint only).
float twoVertexWeight(const PathDensities& d, int s, EmissionMode mode, float exponent, float kappa);

}  // namespace tb
