#include "integrators/photon/ppm.h"

#include "core/lights/image_emission.h"
#include "integrators/photon/photon_mapper.h"

namespace tb {

std::vector<ParamSpec> progressivePhotonMapperParams() {
    return {{"photons_per_pass", "50000", "photons traced (and their range-search structure built) per pass"},
            photonAlphaParam(),
            photonInitialRadiusParam(),
            {"radius", "global",
             "radius rule: global (the Knaus-Zwicker schedule, one r_i everywhere) or pixel (each pixel's radius from "
             "Hachisuka and Jensen's statistics of the photons its visible points found)"},
            {"estimate", "gather",
             "what the photons estimate at the visible point: gather (direct light by light sampling and a cosine "
             "sample under MIS; the cosine sample reads the global map where it lands, a caustic map of "
             "photons_per_pass photons the L S+ D light), nee (stochastic PPM as in pbrt: direct light by light "
             "sampling and the cosine sample, the photons the rest) or photons (all of it)"},
            photonKernelParam(),
            photonVisualizeParam(),
            // The grid: the same image bits as the trees, about 2x the speed (its
            // build is a counting sort, a k-d tree's per pass is most of ppm's time).
            photonIndexParam("grid"),
            lightSamplerParam(),
            lightPathsParam()};
}

std::unique_ptr<Integrator> makeProgressivePhotonMapper(const ParamMap& p) {
    PhotonMapperConfig c;
    c.name = "ppm";
    c.photons = p.getInt("photons_per_pass");
    readPhotonCommonParams(p, c);
    if (c.photons < 1) throw ParamError("ppm: photons_per_pass must be >= 1");
    c.streamsPerPass = 1;
    const std::string radius = p.getString("radius");
    if (radius != "global" && radius != "pixel") throw ParamError("ppm: radius '" + radius + "' (valid: global, pixel)");
    c.radius = radius == "pixel" ? PhotonRadius::Pixel : PhotonRadius::Shrinking;
    c.readGlobal = true;
    const std::string estimate = p.getString("estimate");
    if (estimate != "gather" && estimate != "nee" && estimate != "photons")
        throw ParamError("ppm: estimate '" + estimate + "' (valid: gather, nee, photons)");
    // With NEE the visible point's direct light is light sampling plus the
    // cosine sample's emission (MIS), so the photons stored at their first
    // surface hit from the luminaire (L D) are left out of the estimate; a
    // photon that reached its surface through a specular chain (L S+ D)
    // stays in: neither NEE nor the cosine sample, which counts only the
    // emission it hits directly, finds that light.
    c.nee = c.cosineBounce = estimate != "photons";
    if (c.nee) c.mark = PhotonMark::Direct;
    // Gathering: the global map (every photon) is read one bounce later, where
    // the cosine sample lands, so the light it holds there is the visible
    // point's indirect light; the L S+ D light at the visible point itself
    // comes from the caustic map (pm's split, with the shrinking radius).
    if (estimate == "gather") {
        if (c.radius == PhotonRadius::Pixel)
            throw ParamError("ppm: estimate=gather reads the map away from the pixel's visible point; radius=pixel needs "
                             "estimate=nee or estimate=photons");
        c.gather = true;
        c.readGlobal = false;
        c.mark = PhotonMark::SpecularChain;
        c.causticPhotons = c.photons;
        c.streamsPerPass = 2;
    }
    return makePhotonMapper(std::move(c));
}

}  // namespace tb
