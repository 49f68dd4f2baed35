// The photon-mapping family (Jensen's two-pass method and its progressive
// forms) as one integrator: one class owns the per-pass photon tracing and
// map building, the camera's eye walk to its first diffuse vertex, the
// density estimates there, the counters, the statistics and the memory
// estimate; a configuration says what differs. pm, ppm and vpm are three
// configurations (pm.cpp, ppm.cpp, vpm.cpp: their parameters, defaults and
// checks). The merging methods with MIS, bpm and vcm, are not among them
// (integrators/bidirectional/vcm.cpp): they share the photon map, the
// fixed-radius query (density.h), the emitter and the walk, not this class.
//
// Per pass: a global (surface) map of `photons`, and where the configuration
// and the scene call for them a caustic map (L S+ D, scenes with mirrors or
// glass) and a volume map (scenes with media); then one camera sample per
// pixel. Every map's photons leave luminaires chosen by power or, with
// light_paths=image (the default), by their estimated contribution to the
// image (core/lights/image_emission.h), estimated once in the first pass. At the first diffuse vertex x, in this order:
//   direct light   light sampling with MIS (core/lights/direct_light.h);
//                  with media, the cosine sample's emission joins it, both
//                  with transmittance
//   caustic map    R / pi E_caustic(x)
//   global map     R / pi E_global(x), read directly (marked photons left
//                  out where light sampling or the caustic map has them)
//   cosine bounce  the emission it finds (MIS with light sampling) and, with
//                  final gathering, the global map at the diffuse vertex it
//                  reaches through specular chains
// E is a k-nearest estimate or, for the shrinking rule, a fixed radius per
// pass (integrators/photon/density.h). In a medium the camera ray either
// ends at a delta-tracked collision (single scattering by light sampling, the
// volume map for the rest), marches through it, or gathers the volume photons
// along the segment (the beam estimate) and ends at a collision for single
// scattering alone.
#pragma once

#include <memory>
#include <string>

#include "core/lights/emission.h"
#include "core/lights/light_sampler.h"
#include "core/photon_map/photon_map.h"
#include "core/render/integrator.h"
#include "core/render/params.h"
#include "core/scene/medium.h"
#include "integrators/photon/density.h"
#include "integrators/photon/photon_tracer.h"

namespace tb {

enum class PhotonRadius : uint8_t {
    Knn,        // distance to the k-th nearest photon, capped at maxRadius
    Shrinking,  // Knaus and Zwicker 2011: r_{i+1}^2 = r_i^2 (i + alpha) / (i + 1)
    // Per pixel, Hachisuka and Jensen 2009's statistics: M photons found at the
    // pixel's visible point in a pass, N_{i+1} = N_i + alpha M,
    // r_{i+1}^2 = r_i^2 (N_i + alpha M) / (N_i + M). Each pass's estimate uses
    // that pass's photons at the pixel's radius and the image averages the
    // passes (Knaus and Zwicker's form), where Hachisuka and Jensen carry the
    // flux tau from pass to pass.
    Pixel,
};

// Camera rays in media: a delta-tracked collision (single scattering by light
// sampling, the volume map's point estimate for the rest), ray marching, or
// the collision for single scattering and the beam estimate (Jarosz, Zwicker
// and Jensen 2008) of the volume map over the whole segment for the rest.
enum class VolumeEstimator : uint8_t { Collision, March, Beam };

// Members a ParamSpec holds (k, radii, alpha, kernel, index, light sampler,
// light paths, step, majorant) have no default here: readPhotonCommonParams and the
// configurations set them from the spec.
struct PhotonMapperConfig {
    std::string name;
    // Maps traced per pass (photons emitted).
    int photons = 0;          // the global (surface) map
    int causticPhotons = 0;   // the caustic map (scenes with mirrors or glass; 0: none)
    int volumePhotons = 0;    // the volume map (media only)
    std::string globalMapName = "global";  // its name in statistics ("surface" for vpm)
    int streamsPerPass = 2;   // photon streams reserved per pass (pass p uses base + streamsPerPass p + map)
    PhotonMark mark = PhotonMark::SpecularChain;
    bool media = false;       // handles participating media (volume map, camera estimator)
    // The density estimate.
    PhotonRadius radius = PhotonRadius::Knn;
    int k = 0;
    float maxRadius = 0;      // Knn cap in m (0: 0.1 x the scene's smallest extent)
    float initialRadius = 0;  // shrinking r_1 in m (0: initialRadius() in photon_tracer.h)
    float alpha = 0;
    PhotonKernel kernel{};
    PhotonIndexKind index{};
    // At the first diffuse vertex.
    bool nee = false;         // direct light by light sampling
    bool readGlobal = true;   // the global map read at the vertex
    bool gather = false;      // final gathering through the cosine bounce (pm)
    bool cosineBounce = false;  // the cosine bounce at all (emission MIS; gathering if `gather`)
    bool visualize = false;   // layer "photons": the global map's flux density at the vertex
    LightSamplerKind lightSampler{};
    // Which luminaires the photons leave (light_paths): by power or by the
    // image-driven estimate, made once in the first pass.
    EmissionKind lightPaths{};
    // Media.
    VolumeEstimator estimator = VolumeEstimator::Collision;
    float step = 0;           // ray-marching step in m
    MajorantMode majorant{};
};

std::unique_ptr<Integrator> makePhotonMapper(PhotonMapperConfig config);
const char* volumeEstimatorName(VolumeEstimator e);

// Parameter specs the family's members share (same key, same meaning).
ParamSpec photonKernelParam();
ParamSpec photonIndexParam(const char* defaultValue = "flann");
ParamSpec photonVisualizeParam();
ParamSpec photonMaxRadiusParam();
ParamSpec photonAlphaParam();          // the shrinking radius rule's alpha
ParamSpec photonInitialRadiusParam();  // and its r_1
// Reads the shared keys the integrator's spec has (k, max_radius, alpha,
// initial_radius, kernel, index, visualize, light_sampler, light_paths) into `c`; a bad value is a ParamError
// naming the integrator (c.name).
void readPhotonCommonParams(const ParamMap& p, PhotonMapperConfig& c);

}  // namespace tb
