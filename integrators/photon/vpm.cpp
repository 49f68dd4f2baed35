#include "integrators/photon/vpm.h"

#include "core/lights/image_emission.h"
#include "integrators/photon/photon_mapper.h"

namespace tb {

std::vector<ParamSpec> volumetricPhotonMapperParams() {
    return {{"photons", "50000", "photons emitted per pass for the surface map"},
            {"volume_photons", "50000", "photons emitted per pass for the volume map (scenes with media)"},
            {"radius", "knn",
             "radius rule: knn (k nearest within max_radius) or shrinking (consistent, Knaus and Zwicker: per pass the "
             "surface r^2 and the volume r^3 shrink by (i + alpha) / (i + 1))"},
            {"k", "50", "nearest photons per radiance estimate (surface and volume; radius=knn)"},
            photonMaxRadiusParam(),
            photonAlphaParam(),
            photonInitialRadiusParam(),
            photonIndexParam(),
            {"estimator", "collision",
             "camera rays in media: collision (delta tracking), march (ray marching) or beam (the volume photons "
             "within the radius of the camera ray, weighted by transmittance; radius=shrinking)"},
            {"step", "0.05", "ray-marching step in m (estimator=march)"},
            {"majorant", "grid", "majorant for delta/ratio tracking: grid or global"},
            lightSamplerParam(),
            lightPathsParam()};
}

std::unique_ptr<Integrator> makeVolumetricPhotonMapper(const ParamMap& p) {
    PhotonMapperConfig c;
    c.name = "vpm";
    c.globalMapName = "surface";
    c.mark = PhotonMark::Direct;
    c.media = true;
    c.photons = p.getInt("photons");
    c.volumePhotons = p.getInt("volume_photons");
    c.step = p.getFloat("step");
    readPhotonCommonParams(p, c);
    c.kernel = parsePhotonKernel(photonKernelParam().defaultValue);  // no kernel key: the family's default
    const std::string e = p.getString("estimator");
    if (e == "collision") c.estimator = VolumeEstimator::Collision;
    else if (e == "march") c.estimator = VolumeEstimator::March;
    else if (e == "beam") c.estimator = VolumeEstimator::Beam;
    else throw ParamError("vpm: estimator '" + e + "' (valid: collision, march, beam)");
    try {
        c.majorant = parseMajorantMode(p.getString("majorant"));
    } catch (const std::invalid_argument& x) {
        throw ParamError(std::string("vpm: ") + x.what());
    }
    if (c.photons < 0 || c.volumePhotons < 0) throw ParamError("vpm: photons and volume_photons must be >= 0");
    if (!(c.step > 0)) throw ParamError("vpm: step must be > 0");
    const std::string radius = p.getString("radius");
    if (radius != "knn" && radius != "shrinking") throw ParamError("vpm: radius '" + radius + "' (valid: knn, shrinking)");
    c.radius = radius == "knn" ? PhotonRadius::Knn : PhotonRadius::Shrinking;
    if (c.estimator == VolumeEstimator::Beam && c.radius != PhotonRadius::Shrinking)
        throw ParamError("vpm: estimator=beam gathers within a fixed radius per pass: it needs radius=shrinking");
    c.nee = true;
    c.readGlobal = true;
    return makePhotonMapper(std::move(c));
}

}  // namespace tb
