#include "integrators/registry.h"

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include "integrators/bidirectional/bdpt.h"
#include "integrators/bidirectional/lt.h"
#include "integrators/bidirectional/vcm.h"
#include "integrators/path/pt.h"
#include "integrators/path/ptmis.h"
#include "integrators/photon/pm.h"
#include "integrators/photon/ppm.h"
#include "integrators/photon/vpm.h"

namespace tb {

namespace {
// The built-in integrators, then those registered from outside the tree
// (RegisterIntegrator), in registration order.
std::vector<IntegratorInfo>& table() {
    static std::vector<IntegratorInfo> t = {
        {"bdpt", "bidirectional path tracing, all strategies, MIS", "Veach and Guibas 1995; Veach 1997, ch. 10; Grittmann et al. 2019 (vmis)",
         bdptParams(), makeBdpt, {}},
        {"pt", "path tracing, next-event estimation + MIS", "Kajiya 1986; Veach 1997, sec. 9.2", pathTracerParams(),
         makePathTracer, {.media = true}},
        {"ptmis", "path tracing with light, BSDF or MIS sampling of direct light (the guide's example)",
         "Veach 1997, ch. 9", ptmisParams(), makePtmis, {}},
        {"lt", "light tracing (BDPT's t = 1 strategies alone)", "Arvo and Kirk 1990; Veach 1997, sec. 10.2",
         lightTracerParams(), makeLightTracer, {}},
        {"pm", "photon mapping (Jensen): global + caustic FLANN maps, final gathering", "Jensen 1996; Jensen 2001",
         photonMapperParams(), makePhotonMapper, {}},
        {"ppm", "progressive photon mapping (Knaus-Zwicker), shrinking radius", "Knaus and Zwicker 2011",
         progressivePhotonMapperParams(), makeProgressivePhotonMapper, {}},
        {"vpm", "volumetric photon mapping (Jensen-Christensen): surface + volume FLANN maps",
         "Jensen and Christensen 1998", volumetricPhotonMapperParams(), makeVolumetricPhotonMapper, {.media = true}},
        {"vcm", "vertex connection and merging: bdpt's connections and photon merging under one MIS",
         "Georgiev et al. 2012; Hachisuka et al. 2012", vcmParams(), makeVcm, {}},
        {"bpm", "bidirectional photon mapping: vcm's merges alone", "Vorba 2011; Georgiev et al. 2012", bpmParams(),
         makeBpm, {}},
    };
    return t;
}
}  // namespace

const std::vector<IntegratorInfo>& integratorRegistry() { return table(); }

RegisterIntegrator::RegisterIntegrator(IntegratorInfo info) {
    for (const auto& i : table())
        if (i.name == info.name) {
            std::fprintf(stderr, "testbed: two integrators are named '%s'; rename one\n", info.name.c_str());
            std::abort();
        }
    info.outOfTree = true;
    table().push_back(std::move(info));
}

std::vector<std::string> integratorNames() {
    std::vector<std::string> n;
    for (const auto& i : integratorRegistry()) n.push_back(i.name);
    return n;
}

const IntegratorInfo& integratorInfo(const std::string& name) {
    for (const auto& info : integratorRegistry())
        if (info.name == name) return info;
    std::string valid;
    for (const auto& n : integratorNames()) valid += (valid.empty() ? "" : ", ") + n;
    throw ParamError("unknown integrator '" + name + "' (valid: " + valid + ")");
}

ParamMap validatedParams(const std::string& name, ParamMap params) {
    params.validate(name, integratorInfo(name).params);
    return params;
}

std::unique_ptr<Integrator> makeIntegrator(const std::string& name, ParamMap params) {
    return integratorInfo(name).make(validatedParams(name, std::move(params)));
}

void requireSupport(const std::string& name, const Scene& scene) {
    if (!scene.features().media || integratorInfo(name).caps.media) return;
    std::string able;
    for (const auto& i : integratorRegistry())
        if (i.caps.media) able += (able.empty() ? "" : ", ") + i.name;
    throw std::runtime_error("integrator '" + name + "' does not handle participating media (" + scene.path() +
                             " has 'v' lines); integrators that do: " + able);
}

namespace {
// A cell of the markdown table: '|' escaped.
std::string cell(const std::string& s) {
    std::string out;
    for (char c : s) out += c == '|' ? std::string("\\|") : std::string(1, c);
    return out;
}
}  // namespace

std::string integratorTable(bool markdown) {
    std::ostringstream s;
    if (!markdown) {
        s << "Integrators and their --param keys:\n";
        for (const auto& info : integratorRegistry()) {
            s << "  " << info.name << ": " << info.summary << (info.caps.media ? " [media]" : "") << "\n";
            for (const auto& p : info.params) s << "      " << p.name << "=" << p.defaultValue << "  " << p.help << "\n";
        }
        return s.str();
    }
    s << "| integrator | method | after | media | `--param` keys (defaults) |\n|---|---|---|---|---|\n";
    for (const auto& info : integratorRegistry()) {
        std::string keys;
        for (const auto& p : info.params) keys += (keys.empty() ? "`" : ", `") + p.name + "=" + p.defaultValue + "`";
        s << "| `" << info.name << "` | " << cell(info.summary) << " | " << cell(info.reference) << " | "
          << (info.caps.media ? "yes" : "no") << " | " << cell(keys) << " |\n";
    }
    return s.str();
}

}  // namespace tb
