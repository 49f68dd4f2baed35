// The one table from integrator name to factory and parameter spec.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/render/integrator.h"
#include "core/render/params.h"
#include "core/sampling/sampler.h"
#include "core/scene/scene.h"

namespace tb {

// What an integrator renders beyond opaque surfaces in vacuum.
struct Capabilities {
    bool media = false;  // participating media ('v' lines)
    // Passes are not independent (Markov chains carry state from pass to
    // pass): errors come from the integrator's independent groups of chains
    // (integrators/mcmc/metropolis.h), not from the spread of passes.
    bool correlatedPasses = false;
};

// The shared parts a fair comparison of methods needs each method to have
// wherever it applies:
//   light_choice  which luminaire next-event estimation (and bdpt's s = 1)
//                 samples: `light_sampler` (core/lights/light_sampler.h)
//   light_paths   which luminaire a light subpath or photon starts from:
//                 `light_paths` (core/lights/image_emission.h)
//   sampler       the numbers of each pixel sample: --sampler
//   mis           the weights of techniques that can make the same path
//   media         participating media (Capabilities::media)
// Every integrator declares all five in its registry entry, once: where a part
// applies, the switches that choose its variant (a --param key, or --sampler,
// with the values the integrator accepts; the default is the ParamSpec's, or
// the CLI's sampler); where it does not, why, in a few words.
// tests/parts_test.cpp holds each declaration to what the integrator does.
enum class PartKind : uint8_t { LightChoice, LightPaths, Sampler, Mis, Media };
inline constexpr PartKind kPartKinds[] = {PartKind::LightChoice, PartKind::LightPaths, PartKind::Sampler, PartKind::Mis,
                                          PartKind::Media};
const char* partName(PartKind kind);  // "light_choice", "light_paths", "sampler", "mis", "media"

// One switch of a part: a --param key of the integrator (or "--sampler") and
// the values the integrator accepts for it.
struct PartChoice {
    std::string key;
    std::vector<std::string> values;
};

struct Part {
    PartKind kind = PartKind::LightChoice;
    bool applies = false;
    std::vector<PartChoice> choices;  // where it applies: its switches (none: nothing to choose)
    std::string note;  // where it does not apply: why (required); where it does: what is fixed, if anything
};

// Declarations for the table and for RegisterIntegrator.
Part lightChoicePart();  // light_choice by `light_sampler`: spatial, tree, power, uniform
Part lightPathsPart();   // light_paths by `light_paths`: image, power
Part samplerPart();      // sampler by --sampler: independent, stratified, sobol
Part appliesPart(PartKind kind, std::vector<PartChoice> choices = {}, std::string note = {});
Part notApplicable(PartKind kind, std::string why);

struct IntegratorInfo {
    std::string name;
    std::string summary;  // the method, one line
    std::string reference;  // the paper it follows
    std::vector<ParamSpec> params;
    std::unique_ptr<Integrator> (*make)(const ParamMap&);
    Capabilities caps;
    std::vector<Part> parts;  // one per PartKind (see Part)
    bool outOfTree = false;  // registered by RegisterIntegrator (set there)
};

const std::vector<IntegratorInfo>& integratorRegistry();

// Registration without editing the table, for integrators compiled in from a
// folder outside the tree (CMake option TESTBED_EXTRA_INTEGRATORS; see
// integrators/README.md): one namespace-scope object in the integrator's
// .cpp, constructed before main,
//   static const tb::RegisterIntegrator kRegistration({"name", "summary", "paper", params(), make, {}, parts});
// A name already taken, or parts not declared one per PartKind (partsProblem),
// ends the program with a message.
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
// The integrator's declared part of `kind` (ParamError if it declares none).
const Part& partOf(const IntegratorInfo& info, PartKind kind);
// What is wrong with the declaration's form, or "" if nothing: every kind
// exactly once, a reason where a part does not apply, no empty switch.
std::string partsProblem(const IntegratorInfo& info);
// The part values a run used, one per kind in kPartKinds order, for the
// sidecar's "parts": a switch's value (`key=value` unless the key is the
// part's own: light_sampler, light_paths, --sampler), "(ran X)" where the
// integrator's stats report that it used another (one-luminaire scenes get
// `power`), "(no KEY parameter)" where the declaration names a key the
// integrator lacks; "yes" for a part without switches, "-" where it does not apply;
// media "no" on a scene without media.
std::vector<std::pair<std::string, std::string>> partsUsed(const IntegratorInfo& info, const ParamMap& validated,
                                                           SamplerKind sampler, bool sceneHasMedia,
                                                           const IntegratorStats& stats);
// The parameter table of every integrator, as `testbed --list` prints it
// (markdown = false) or as the README's tables (markdown = true), each with
// the integrators' parts.
std::string integratorTable(bool markdown);

}  // namespace tb
