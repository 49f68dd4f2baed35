#include "integrators/photon/ppm.h"

#include "integrators/photon/photon_mapper.h"

namespace tb {

std::vector<ParamSpec> progressivePhotonMapperParams() {
    return {{"photons_per_pass", "50000", "photons traced (and a new FLANN tree built) per pass"},
            {"alpha", "0.6667", "radius reduction, r_{i+1}^2 = r_i^2 (i + alpha) / (i + 1); in (0, 1)"},
            {"initial_radius", "0", "r_1 in m (0: 0.02 x the smallest extent of the scene's bounds)"},
            {"radius", "global",
             "radius rule: global (the Knaus-Zwicker schedule, one r_i everywhere) or pixel (each pixel's radius from "
             "Hachisuka and Jensen's statistics of the photons its visible points found)"},
            {"nee", "false",
             "direct light at the visible point by light sampling and a cosine sample under MIS (stochastic PPM as in "
             "pbrt); the photons then carry only the light that NEE does not estimate (false: photons alone)"},
            photonKernelParam(),
            photonVisualizeParam(),
            // The grid: the same image bits as the trees, about 2x the speed (its
            // build is a counting sort, a k-d tree's per pass is most of ppm's time).
            photonIndexParam("grid"),
            lightSamplerParam()};
}

std::unique_ptr<Integrator> makeProgressivePhotonMapper(const ParamMap& p) {
    PhotonMapperConfig c;
    c.name = "ppm";
    c.photons = p.getInt("photons_per_pass");
    c.alpha = p.getFloat("alpha");
    c.initialRadius = p.getFloat("initial_radius");
    readPhotonCommonParams(p, c);
    if (c.photons < 1) throw ParamError("ppm: photons_per_pass must be >= 1");
    if (!(c.alpha > 0 && c.alpha < 1)) throw ParamError("ppm: alpha must be in (0, 1)");
    if (!(c.initialRadius >= 0)) throw ParamError("ppm: initial_radius must be >= 0");
    c.streamsPerPass = 1;
    const std::string radius = p.getString("radius");
    if (radius != "global" && radius != "pixel") throw ParamError("ppm: radius '" + radius + "' (valid: global, pixel)");
    c.radius = radius == "pixel" ? PhotonRadius::Pixel : PhotonRadius::Shrinking;
    c.readGlobal = true;
    // With NEE the visible point's direct light is light sampling plus the
    // cosine sample's emission (MIS), so the photons stored at their first
    // surface hit from the luminaire (L D) are left out of the estimate; a
    // photon that reached its surface through a specular chain (L S+ D)
    // stays in: neither NEE nor the cosine sample, which counts only the
    // emission it hits directly, finds that light.
    c.nee = p.getBool("nee");
    c.cosineBounce = c.nee;
    if (c.nee) c.mark = PhotonMark::Direct;
    return makePhotonMapper(std::move(c));
}

}  // namespace tb
