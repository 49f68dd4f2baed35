#include "integrators/photon/ppm.h"

#include "integrators/photon/photon_mapper.h"

namespace tb {

std::vector<ParamSpec> progressivePhotonMapperParams() {
    return {{"photons_per_pass", "50000", "photons traced (and a new FLANN tree built) per pass"},
            {"alpha", "0.6667", "radius reduction, r_{i+1}^2 = r_i^2 (i + alpha) / (i + 1); in (0, 1)"},
            {"initial_radius", "0", "r_1 in m (0: 0.02 x the smallest extent of the scene's bounds)"},
            photonKernelParam(),
            photonVisualizeParam(),
            photonIndexParam()};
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
    c.radius = PhotonRadius::Shrinking;
    c.readGlobal = true;
    return makePhotonMapper(std::move(c));
}

}  // namespace tb
