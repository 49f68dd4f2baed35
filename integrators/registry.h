// The one table from integrator name to factory and parameter spec.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/render/integrator.h"
#include "core/scene/scene.h"
#include "core/render/params.h"

namespace tb {

// What an integrator renders beyond opaque surfaces in vacuum.
struct Capabilities {
    bool media = false;  // participating media ('v' lines)
};

struct IntegratorInfo {
    std::string name;
    std::string summary;  // the method, one line
    std::string reference;  // the paper it follows
    std::vector<ParamSpec> params;
    std::unique_ptr<Integrator> (*make)(const ParamMap&);
    Capabilities caps;
    bool outOfTree = false;  // registered by RegisterIntegrator (set there)
};

const std::vector<IntegratorInfo>& integratorRegistry();

// Registration without editing the table, for integrators compiled in from a
// folder outside the tree (CMake option TESTBED_EXTRA_INTEGRATORS; see
// integrators/README.md): one namespace-scope object in the integrator's
// .cpp, constructed before main,
//   static const tb::RegisterIntegrator kRegistration({"name", "summary", "paper", params(), make, {}});
// A name already taken ends the program with a message.
struct RegisterIntegrator {
    explicit RegisterIntegrator(IntegratorInfo info);
};
std::vector<std::string> integratorNames();
// The integrator's parameters checked against its spec, defaults filled in
// (unknown integrator or key: ParamError listing the valid ones).
ParamMap validatedParams(const std::string& name, ParamMap params);
std::unique_ptr<Integrator> makeIntegrator(const std::string& name, ParamMap params);
const IntegratorInfo& integratorInfo(const std::string& name);  // ParamError if unknown
// Refuses (std::runtime_error) a scene that calls for what the integrator's
// capabilities lack, naming the integrators that have them.
void requireSupport(const std::string& name, const Scene& scene);
// The parameter table of every integrator, as `testbed --list` prints it
// (markdown = false) or as the README's table (markdown = true).
std::string integratorTable(bool markdown);

}  // namespace tb
