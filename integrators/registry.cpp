#include "integrators/registry.h"

#include <cstdio>
#include <cstdlib>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "core/lights/emission.h"
#include "core/lights/light_sampler.h"
#include "integrators/bidirectional/bdpt.h"
#include "integrators/bidirectional/lt.h"
#include "integrators/bidirectional/vcm.h"
#include "integrators/path/pt.h"
#include "integrators/mcmc/mmlt.h"
#include "integrators/mcmc/pssmlt.h"
#include "integrators/path/ptmis.h"
#include "integrators/photon/pm.h"
#include "integrators/photon/ppm.h"
#include "integrators/photon/vpm.h"

namespace tb {

const char* partName(PartKind kind) {
    switch (kind) {
        case PartKind::LightChoice: return "light_choice";
        case PartKind::LightPaths: return "light_paths";
        case PartKind::Sampler: return "sampler";
        case PartKind::Mis: return "mis";
        case PartKind::Media: return "media";
    }
    return "?";
}

Part lightChoicePart() {
    std::vector<std::string> v;
    for (auto k : {LightSamplerKind::Spatial, LightSamplerKind::Tree, LightSamplerKind::Power, LightSamplerKind::Uniform})
        v.push_back(lightSamplerName(k));
    return {PartKind::LightChoice, true, {{"light_sampler", v}}, {}};
}

Part lightPathsPart() {
    return {PartKind::LightPaths, true, {{"light_paths", {emissionName(EmissionKind::Image), emissionName(EmissionKind::Power)}}}, {}};
}

Part samplerPart() {
    std::vector<std::string> v;
    for (auto k : {SamplerKind::Independent, SamplerKind::Stratified, SamplerKind::Sobol}) v.push_back(samplerName(k));
    return {PartKind::Sampler, true, {{"--sampler", v}}, {}};
}

Part appliesPart(PartKind kind, std::vector<PartChoice> choices, std::string note) {
    return {kind, true, std::move(choices), std::move(note)};
}

Part notApplicable(PartKind kind, std::string why) { return {kind, false, {}, std::move(why)}; }

namespace {
// The key a part's own switch has (its value alone names the variant), or "".
std::string ownKey(PartKind kind) {
    switch (kind) {
        case PartKind::LightChoice: return "light_sampler";
        case PartKind::LightPaths: return "light_paths";
        case PartKind::Sampler: return "--sampler";
        default: return "";
    }
}

// The built-in integrators, then those registered from outside the tree
// (RegisterIntegrator), in registration order.
std::vector<IntegratorInfo>& table() {
    using K = PartKind;
    const Part noLightPaths = notApplicable(K::LightPaths, "camera paths only, no light subpaths or photons");
    Part chainSampler = samplerPart();
    chainSampler.note = "the camera rays of the emission seen directly; the chains draw their own numbers";
    static std::vector<IntegratorInfo> t = {
        {"bdpt", "bidirectional path tracing, all strategies, MIS", "Veach and Guibas 1995; Veach 1997, ch. 10; Grittmann et al. 2019 (vmis)",
         bdptParams(), makeBdpt, {.media = true},
         {lightChoicePart(), lightPathsPart(), samplerPart(),
          appliesPart(K::Mis, {{"mis", {"balance", "power"}}, {"vmis", {"true", "false"}},
                               {"emission", {"footprint", "veach", "camera", "light"}}}),
          appliesPart(K::Media, {}, "medium vertices by delta tracking, ratio-tracked connections")}},
        {"pt", "path tracing, next-event estimation + MIS", "Kajiya 1986; Veach 1997, sec. 9.2", pathTracerParams(),
         makePathTracer, {.media = true},
         {lightChoicePart(), noLightPaths, samplerPart(),
          appliesPart(K::Mis, {{"nee", {"true", "false"}}}, "power heuristic; nee=false: BSDF sampling alone"),
          appliesPart(K::Media, {{"majorant", {"grid", "global"}}}, "delta and ratio tracking")}},
        {"ptmis", "path tracing with light, BSDF or MIS sampling of direct light (the guide's example)",
         "Veach 1997, ch. 9", ptmisParams(), makePtmis, {},
         {lightChoicePart(), noLightPaths, samplerPart(),
          appliesPart(K::Mis, {{"strategy", {"mis", "light", "bsdf"}}, {"heuristic", {"balance", "power"}}}),
          notApplicable(K::Media, "surfaces only, no medium tracking")}},
        {"lt", "light tracing (BDPT's t = 1 strategies alone)", "Arvo and Kirk 1990; Veach 1997, sec. 10.2",
         lightTracerParams(), makeLightTracer, {.media = true},
         {notApplicable(K::LightChoice, "no next-event estimation; its s = 1 is its own light subpath vertex"),
          lightPathsPart(), samplerPart(),
          appliesPart(K::Mis, {{"emission", {"light", "camera", "veach", "footprint"}}},
                      "two-vertex paths: the camera ray against the light path"),
          appliesPart(K::Media, {}, "medium vertices by delta tracking, ratio-tracked connections")}},
        {"pm", "photon mapping (Jensen): global + caustic FLANN maps, final gathering", "Jensen 1996; Jensen 2001",
         photonMapperParams(), makePhotonMapper, {},
         {lightChoicePart(), lightPathsPart(), samplerPart(),
          appliesPart(K::Mis, {}, "light sample and cosine sample, power heuristic"),
          notApplicable(K::Media, "surfaces only (vpm is the photon mapper with media)")}},
        {"ppm", "progressive photon mapping (Knaus-Zwicker), shrinking radius", "Knaus and Zwicker 2011",
         progressivePhotonMapperParams(), makeProgressivePhotonMapper, {},
         {lightChoicePart(), lightPathsPart(), samplerPart(),
          appliesPart(K::Mis, {}, "light sample and cosine sample, power heuristic; estimate=photons: none"),
          notApplicable(K::Media, "surfaces only (vpm is the photon mapper with media)")}},
        {"vpm", "volumetric photon mapping (Jensen-Christensen): surface + volume FLANN maps",
         "Jensen and Christensen 1998", volumetricPhotonMapperParams(), makeVolumetricPhotonMapper, {.media = true},
         {lightChoicePart(), lightPathsPart(), samplerPart(),
          appliesPart(K::Mis, {}, "light sample and cosine sample, power heuristic"),
          appliesPart(K::Media, {{"majorant", {"grid", "global"}}, {"estimator", {"collision", "march"}}},
                      "estimator=beam needs radius=shrinking")}},
        {"vcm", "vertex connection and merging: bdpt's connections and photon merging under one MIS",
         "Georgiev et al. 2012; Hachisuka et al. 2012", vcmParams(), makeVcm, {.media = true},
         {lightChoicePart(), lightPathsPart(), samplerPart(),
          appliesPart(K::Mis, {{"mis", {"balance", "power"}}, {"vmis", {"true", "false"}},
                               {"emission", {"footprint", "veach"}}, {"merge", {"first", "all"}},
                               {"merge_choice", {"moments", "always", "checker"}}, {"camis", {"false", "true"}}},
                      "merges weighed against connections (Georgiev et al. 2012), merging per block where it pays; camis: correlation-aware merges"),
          appliesPart(K::Media, {}, "medium vertices; point-point merges in 3-D at medium vertices, r_v shrinking")}},
        {"bpm", "bidirectional photon mapping: vcm's merges, with next-event estimation", "Vorba 2011; Georgiev et al. 2012", bpmParams(),
         makeBpm, {.media = true},
         {lightChoicePart(), lightPathsPart(), samplerPart(),
          appliesPart(K::Mis, {{"mis", {"balance", "power"}}, {"nee", {"true", "false"}}, {"merge", {"first", "all"}},
                               {"camis", {"false", "true"}}},
                      "merges against merges, s = 0 and next-event estimation (s = 1); camis: correlation-aware merges"),
          appliesPart(K::Media, {}, "medium vertices; point-point merges in 3-D at medium vertices, r_v shrinking")}},
        {"pssmlt", "primary sample space MLT over pt's paths (Markov chains, bootstrap b)",
         "Kelemen et al. 2002; Veach and Guibas 1997", pssmltParams(), makePssmlt, {.media = true, .correlatedPasses = true},
         {lightChoicePart(), noLightPaths, chainSampler,
          appliesPart(K::Mis, {{"nee", {"true", "false"}}}, "pt's power heuristic within each path"),
          appliesPart(K::Media, {{"majorant", {"grid", "global"}}}, "pt's tracking, its draws fresh per proposal")}},
        {"mmlt", "multiplexed MLT over bdpt's strategies (Markov chains per path length)",
         "Hachisuka, Kaplanyan and Dachsbacher 2014", mmltParams(), makeMmlt, {.media = true, .correlatedPasses = true},
         {lightChoicePart(), lightPathsPart(), chainSampler,
          appliesPart(K::Mis, {{"mis", {"balance", "power"}}, {"emission", {"footprint", "veach", "camera", "light"}}},
                      "bdpt's weights over the strategies of a length; vmis off (measured from independent samples)"),
          appliesPart(K::Media, {}, "bdpt's medium vertices, their tracking draws fresh per proposal")}},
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
    if (const std::string problem = partsProblem(info); !problem.empty()) {
        std::fprintf(stderr, "testbed: integrator '%s': %s (integrators/README.md, 'Shared parts')\n", info.name.c_str(),
                     problem.c_str());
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

const Part& partOf(const IntegratorInfo& info, PartKind kind) {
    for (const auto& p : info.parts)
        if (p.kind == kind) return p;
    throw ParamError("integrator '" + info.name + "' declares no part " + partName(kind));
}

std::string partsProblem(const IntegratorInfo& info) {
    for (PartKind kind : kPartKinds) {
        int n = 0;
        for (const auto& p : info.parts) n += p.kind == kind;
        if (n != 1)
            return std::string("part ") + partName(kind) + " declared " + std::to_string(n) +
                   " times, expected once (applying with its switches, or not, with why)";
    }
    for (const auto& p : info.parts) {
        if (!p.applies && p.note.empty()) return std::string("part ") + partName(p.kind) + " does not apply: say why";
        if (!p.applies && !p.choices.empty()) return std::string("part ") + partName(p.kind) + " does not apply but lists switches";
        for (const auto& c : p.choices)
            if (c.key.empty() || c.values.empty())
                return std::string("part ") + partName(p.kind) + ": a switch without a key or values";
    }
    return "";
}

std::vector<std::pair<std::string, std::string>> partsUsed(const IntegratorInfo& info, const ParamMap& validated,
                                                           SamplerKind sampler, bool sceneHasMedia,
                                                           const IntegratorStats& stats) {
    std::vector<std::pair<std::string, std::string>> used;
    for (PartKind kind : kPartKinds) {
        const Part& part = partOf(info, kind);
        std::string v;
        for (const auto& c : part.choices) {
            const auto param = validated.values().find(c.key);
            std::string value = c.key == "--sampler"              ? std::string(samplerName(sampler))
                                : param != validated.values().end() ? param->second
                                                                    : "(no " + c.key + " parameter)";
            if (const auto ran = stats.text.find(c.key); ran != stats.text.end() && ran->second != value)
                value += " (ran " + ran->second + ")";
            if (!v.empty()) v += ' ';
            v += c.key == ownKey(kind) ? value : c.key + "=" + value;
        }
        if (!part.applies) v = kind == PartKind::Media ? "no" : "-";
        else if (kind == PartKind::Media && !sceneHasMedia) v = "no";
        else if (kind == PartKind::Media) v.insert(0, v.empty() ? "yes" : "yes ");
        else if (v.empty()) v = "yes";
        used.emplace_back(partName(kind), v);
    }
    return used;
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

namespace {
// A part's switches, "key=v1|v2; key2=..." (text) or "`key`: v1, v2; ..." (markdown).
std::string switches(const Part& part, bool markdown) {
    std::string out;
    for (const auto& c : part.choices) {
        std::string values;
        for (const auto& v : c.values) values += (values.empty() ? "" : markdown ? ", " : "|") + v;
        out += (out.empty() ? "" : "; ") + (markdown ? "`" + c.key + "`: " : c.key + "=") + values;
    }
    return out;
}

// One part as a line of --list or a cell of the README's parts table.
std::string partText(const Part& part, bool markdown) {
    if (!part.applies) return "no: " + part.note;
    std::string s = switches(part, markdown);
    if (part.kind == PartKind::Media || s.empty()) s = s.empty() ? "yes" : "yes: " + s;
    if (!part.note.empty()) s += " (" + part.note + ")";
    return s;
}
}  // namespace

std::string integratorTable(bool markdown) {
    std::ostringstream s;
    if (!markdown) {
        s << "Integrators, their --param keys, and their shared parts (integrators/registry.h):\n";
        for (const auto& info : integratorRegistry()) {
            s << "  " << info.name << ": " << info.summary << (info.caps.media ? " [media]" : "") << "\n";
            for (const auto& p : info.params) s << "      " << p.name << "=" << p.defaultValue << "  " << p.help << "\n";
            for (const auto& part : info.parts) {
                s << "    part " << std::left << std::setw(14) << partName(part.kind) << partText(part, false) << "\n";
            }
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
    s << "\n| integrator | light choice | light paths | sampler | MIS | media |\n|---|---|---|---|---|---|\n";
    for (const auto& info : integratorRegistry()) {
        s << "| `" << info.name << "` |";
        for (PartKind kind : kPartKinds) s << " " << cell(partText(partOf(info, kind), true)) << " |";
        s << "\n";
    }
    return s.str();
}

}  // namespace tb
