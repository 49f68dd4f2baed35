#include "registry.h"

#include "bdpt.h"
#include "lt.h"
#include "pt.h"

namespace tb {

const std::vector<IntegratorInfo>& integratorRegistry() {
    static const std::vector<IntegratorInfo> table = {
        {"bdpt", "bidirectional path tracing, all strategies, MIS", bdptParams(), makeBdpt},
        {"pt", "path tracing, next-event estimation + MIS", pathTracerParams(), makePathTracer},
        {"lt", "light tracing (BDPT's t = 1 strategies alone)", lightTracerParams(), makeLightTracer},
    };
    return table;
}

std::vector<std::string> integratorNames() {
    std::vector<std::string> n;
    for (const auto& i : integratorRegistry()) n.push_back(i.name);
    return n;
}

std::unique_ptr<Integrator> makeIntegrator(const std::string& name, ParamMap params) {
    for (const auto& info : integratorRegistry())
        if (info.name == name) {
            params.validate(name, info.params);
            return info.make(params);
        }
    std::string valid;
    for (const auto& n : integratorNames()) valid += (valid.empty() ? "" : ", ") + n;
    throw ParamError("unknown integrator '" + name + "' (valid: " + valid + ")");
}

}  // namespace tb
