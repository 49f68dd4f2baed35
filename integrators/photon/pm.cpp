#include "integrators/photon/pm.h"

#include "core/lights/image_emission.h"
#include "integrators/photon/photon_mapper.h"

namespace tb {

std::vector<ParamSpec> photonMapperParams() {
    return {{"photons", "50000", "photons emitted per pass for the global map"},
            {"caustic_photons", "50000", "photons emitted per pass for the caustic map (scenes with mirrors or glass)"},
            {"k", "50", "nearest photons per radiance estimate"},
            photonMaxRadiusParam(),
            photonKernelParam(),
            {"gather", "true", "final gathering (false: read the global map at the first diffuse hit)"},
            photonVisualizeParam(),
            photonIndexParam(),
            lightSamplerParam(),
            lightPathsParam()};
}

std::unique_ptr<Integrator> makePhotonMapper(const ParamMap& p) {
    PhotonMapperConfig c;
    c.name = "pm";
    c.photons = p.getInt("photons");
    c.causticPhotons = p.getInt("caustic_photons");
    c.gather = p.getBool("gather");
    readPhotonCommonParams(p, c);
    if (c.photons < 0 || c.causticPhotons < 0) throw ParamError("pm: photons and caustic_photons must be >= 0");
    c.radius = PhotonRadius::Knn;
    c.nee = true;
    c.readGlobal = !c.gather;
    c.cosineBounce = true;
    return makePhotonMapper(std::move(c));
}

}  // namespace tb
