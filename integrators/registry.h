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
// Validates params against the spec (unknown key: ParamError listing valid ones).
std::unique_ptr<Integrator> makeIntegrator(const std::string& name, ParamMap params);

}  // namespace tb
