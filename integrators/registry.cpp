#include "registry.h"

#include "bdpt.h"
#include "lt.h"
#include "pm.h"
#include "ppm.h"
#include "pt.h"
#include "vpm.h"

namespace tb {

const std::vector<IntegratorInfo>& integratorRegistry() {
    static const std::vector<IntegratorInfo> table = {
        {"bdpt", "bidirectional path tracing, all strategies, MIS", bdptParams(), makeBdpt},
        {"pt", "path tracing, next-event estimation + MIS", pathTracerParams(), makePathTracer},
        {"lt", "light tracing (BDPT's t = 1 strategies alone)", lightTracerParams(), makeLightTracer},
        {"pm", "photon mapping (Jensen): global + caustic FLANN maps, final gathering", photonMapperParams(), makePhotonMapper},
        {"ppm", "progressive photon mapping (Knaus-Zwicker), shrinking radius", progressivePhotonMapperParams(), makeProgressivePhotonMapper},
        {"vpm", "volumetric photon mapping (Jensen-Christensen): surface + volume FLANN maps", volumetricPhotonMapperParams(), makeVolumetricPhotonMapper},
    };
    return table;
}

std::vector<std::string> integratorNames() {
    std::vector<std::string> n;
    for (const auto& i : integratorRegistry()) n.push_back(i.name);
    return n;
}

namespace {
const IntegratorInfo& findIntegrator(const std::string& name) {
    for (const auto& info : integratorRegistry())
        if (info.name == name) return info;
    std::string valid;
    for (const auto& n : integratorNames()) valid += (valid.empty() ? "" : ", ") + n;
    throw ParamError("unknown integrator '" + name + "' (valid: " + valid + ")");
}
}  // namespace

ParamMap validatedParams(const std::string& name, ParamMap params) {
    params.validate(name, findIntegrator(name).params);
    return params;
}

std::unique_ptr<Integrator> makeIntegrator(const std::string& name, ParamMap params) {
    return findIntegrator(name).make(validatedParams(name, std::move(params)));
}

}  // namespace tb
