// The one table from integrator name to factory and parameter spec.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "../core/integrator.h"
#include "../core/params.h"

namespace tb {

struct IntegratorInfo {
    std::string name;
    std::string summary;
    std::vector<ParamSpec> params;
    std::unique_ptr<Integrator> (*make)(const ParamMap&);
};

const std::vector<IntegratorInfo>& integratorRegistry();
std::vector<std::string> integratorNames();
// The integrator's parameters checked against its spec, defaults filled in
// (unknown integrator or key: ParamError listing the valid ones).
ParamMap validatedParams(const std::string& name, ParamMap params);
std::unique_ptr<Integrator> makeIntegrator(const std::string& name, ParamMap params);

}  // namespace tb
