// Every integrator's declared shared parts (integrators/registry.h: light
// choice, light paths, sampler, MIS, media) against what it does, so that a
// comparison of methods can trust the table and the next integrator cannot
// forget one:
//   - a part that applies: each switch is a key of the integrator's
//     ParamSpecs that it checks (a bogus value is a ParamError), and it renders
//     a tiny scene with each declared value, whose effects or stats name the
//     variant (light_sampler, light_paths) or tell the values apart;
//     light choice and light paths offer every shared variant; media goes with
//     Capabilities::media and renders the cloud; each sampler gives other bits;
//   - a part that does not apply: a reason, no `light_sampler` /
//     `light_paths` key, no media capability, the same bits for every sampler;
//   - a key some integrator declares as a part's switch belongs to that part
//     wherever an integrator has it.
// Renders: 12 x 9 pixels, 2 spp, 3 bounces, seed 7, scene0 (six emitting
// walls: a choice among luminaires exists) or cloud_small. No statistics:
// the checks are exact (names, bits, errors).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "core/render/render.h"
#include "tests/test_util.h"

namespace {

using tb::PartKind;

struct TinyRun {
    std::string effects;
    tb::IntegratorStats stats;
    std::vector<float> image;
    double mean = 0;
    int64_t invalid = 0;
};

const tb::Scene& scene0() {
    static const auto s = tbtest::loadScene("scene0");
    return *s;
}
const tb::Scene& cloud() {
    static const auto s = tbtest::loadScene("cloud_small.geom");
    return *s;
}

TinyRun renderTiny(const tb::Scene& scene, const std::string& name, const std::vector<std::string>& params,
               tb::SamplerKind sampler = tb::SamplerKind::Independent) {
    const tb::Camera camera(tb::CameraParams{}, 12, 9);
    const tb::RenderContext ctx{scene, camera, 3, {}, 7};
    auto integrator = tb::makeIntegrator(name, tb::ParamMap::fromStrings(params));
    tb::RenderSettings settings;
    settings.spp = 2;
    settings.sampler = sampler;
    const tb::RenderOutput out = tb::render(ctx, *integrator, settings);
    TinyRun r;
    r.image = out.film.image(0, out.stats.spp);
    for (float v : r.image) r.mean += v / double(r.image.size());
    r.invalid = out.stats.counters.invalidSamples;
    r.effects = integrator->effects();
    integrator->reportStats(r.stats);
    return r;
}

bool hasParam(const tb::IntegratorInfo& info, const std::string& key) {
    return std::any_of(info.params.begin(), info.params.end(), [&](const tb::ParamSpec& p) { return p.name == key; });
}

const tb::PartChoice* choiceOf(const tb::Part& part, const std::string& key) {
    for (const auto& c : part.choices)
        if (c.key == key) return &c;
    return nullptr;
}

std::string what(const tb::IntegratorInfo& info, const tb::Part& part) {
    return info.name + ", part " + tb::partName(part.kind);
}

// The run's report: effects and the stats' text.
std::string report(const TinyRun& r) {
    std::string s = r.effects;
    for (const auto& [k, v] : r.stats.text) s += " " + k + "=" + v;
    return s;
}

// One switch of an applying part: a checked key of the ParamSpecs; every value
// renders `scene`; the report names the value ("key-with-dashes(value)" in the
// effects, or stats text key = value) where `named`, else tells the values apart.
void checkSwitch(const tb::IntegratorInfo& info, const tb::Part& part, const tb::PartChoice& c, const tb::Scene& scene,
                 bool named) {
    const std::string w = what(info, part) + ", switch " + c.key;
    ASSERT_TRUE(hasParam(info, c.key)) << w << ": declared, but " << info.name << "'s ParamSpecs have no '" << c.key << "'";
    EXPECT_THROW(renderTiny(scene, info.name, {c.key + "=no-such-variant"}), tb::ParamError)
        << w << ": a bogus value is not refused (is the key read?)";
    std::map<std::string, std::string> reports;  // report -> value
    for (const auto& v : c.values) {
        TinyRun r;
        try {
            r = renderTiny(scene, info.name, {c.key + "=" + v});
        } catch (const std::exception& e) {
            ADD_FAILURE() << w << "=" << v << ": " << e.what();
            continue;
        }
        EXPECT_TRUE(std::isfinite(r.mean) && r.mean > 0) << w << "=" << v << ": image mean " << r.mean;
        EXPECT_EQ(r.invalid, 0) << w << "=" << v << ": invalid samples";
        if (named) {
            std::string dashed = c.key;
            std::replace(dashed.begin(), dashed.end(), '_', '-');
            const auto t = r.stats.text.find(c.key);
            EXPECT_TRUE((t != r.stats.text.end() && t->second == v) || r.effects.find(dashed + "(" + v + ")") != std::string::npos)
                << w << "=" << v << ": neither the effects nor the stats name the variant: " << report(r);
        }
        const auto [it, fresh] = reports.emplace(report(r), v);
        EXPECT_TRUE(fresh) << w << ": values " << it->second << " and " << v << " report alike: " << report(r);
    }
}

// Light choice and light paths: the shared key with all its variants, or, where
// the part does not apply, no such key.
void checkSharedKey(const std::string& name, PartKind kind, const std::string& key, const std::vector<std::string>& variants) {
    const tb::IntegratorInfo& info = tb::integratorInfo(name);
    const tb::Part& part = tb::partOf(info, kind);
    if (!part.applies) {
        EXPECT_FALSE(hasParam(info, key)) << what(info, part) << ": declared not to apply (" << part.note << "), but "
                                          << name << "'s ParamSpecs hold '" << key << "'";
        return;
    }
    const tb::PartChoice* c = choiceOf(part, key);
    ASSERT_NE(c, nullptr) << what(info, part) << ": applies, but is not chosen by '" << key << "'";
    for (const auto& v : variants)
        EXPECT_NE(std::find(c->values.begin(), c->values.end(), v), c->values.end())
            << what(info, part) << ": variant " << key << "=" << v << " not offered";
    for (const auto& other : part.choices) checkSwitch(info, part, other, scene0(), other.key == key);
}

class Parts : public testing::TestWithParam<std::string> {};

TEST_P(Parts, DeclaredOncePerKind) {
    const tb::IntegratorInfo& info = tb::integratorInfo(GetParam());
    EXPECT_EQ(tb::partsProblem(info), "") << info.name;
    for (const auto& part : info.parts) {
        EXPECT_TRUE(part.applies || !part.note.empty()) << what(info, part) << ": does not apply, and says not why";
    }
}

TEST_P(Parts, LightChoice) {
    checkSharedKey(GetParam(), PartKind::LightChoice, "light_sampler", {"spatial", "tree", "power", "uniform"});
}

TEST_P(Parts, LightPaths) { checkSharedKey(GetParam(), PartKind::LightPaths, "light_paths", {"image", "power"}); }

TEST_P(Parts, Sampler) {
    const tb::IntegratorInfo& info = tb::integratorInfo(GetParam());
    const tb::Part& part = tb::partOf(info, PartKind::Sampler);
    std::vector<std::string> samplers = {"independent", "stratified", "sobol"};
    if (part.applies) {
        const tb::PartChoice* c = choiceOf(part, "--sampler");
        ASSERT_NE(c, nullptr) << what(info, part) << ": applies, but is not chosen by --sampler";
        samplers = c->values;
        EXPECT_GE(samplers.size(), 2u) << what(info, part) << ": fewer than two samplers";
    }
    std::map<std::vector<float>, std::string> images;  // image -> sampler
    // The chains' sampler reaches only the emission seen directly, which is
    // uniform in scene0: they are checked on scene2, whose emitting ceiling's edge it resolves.
    static const auto scene2 = tbtest::loadScene("scene2.geom");
    const tb::Scene& scene = info.caps.correlatedPasses ? *scene2 : scene0();
    for (const auto& s : samplers) {
        const TinyRun r = renderTiny(scene, info.name, {}, tb::parseSamplerKind(s));
        EXPECT_TRUE(std::isfinite(r.mean) && r.mean > 0) << what(info, part) << " " << s << ": image mean " << r.mean;
        const auto [it, fresh] = images.emplace(r.image, s);
        if (part.applies) {
            EXPECT_TRUE(fresh) << what(info, part) << ": --sampler " << it->second << " and " << s
                               << " give the same bits (are its numbers the sampler's?)";
        }
    }
    if (!part.applies) {
        EXPECT_EQ(images.size(), 1u) << what(info, part) << ": declared not to apply (" << part.note
                                     << "), but the samplers give different images";
    }
}

TEST_P(Parts, Mis) {
    const tb::IntegratorInfo& info = tb::integratorInfo(GetParam());
    const tb::Part& part = tb::partOf(info, PartKind::Mis);
    for (const auto& c : part.choices) checkSwitch(info, part, c, scene0(), false);
}

TEST_P(Parts, Media) {
    const tb::IntegratorInfo& info = tb::integratorInfo(GetParam());
    const tb::Part& part = tb::partOf(info, PartKind::Media);
    EXPECT_EQ(part.applies, info.caps.media) << what(info, part) << ": the declaration and Capabilities::media disagree";
    if (!part.applies) {
        EXPECT_THROW(tb::requireSupport(info.name, cloud()), std::runtime_error) << what(info, part);
        return;
    }
    tb::requireSupport(info.name, cloud());
    const TinyRun r = renderTiny(cloud(), info.name, {});
    EXPECT_TRUE(std::isfinite(r.mean) && r.mean > 0) << what(info, part) << ": cloud image mean " << r.mean;
    EXPECT_EQ(r.invalid, 0) << what(info, part) << ": invalid samples on the cloud";
    for (const auto& c : part.choices) checkSwitch(info, part, c, cloud(), false);
}

// A key declared as some integrator's switch of a part is that part's wherever
// an integrator has it (light_sampler and light_paths: LightChoice, LightPaths).
TEST_P(Parts, KeysBelongToTheirPart) {
    const tb::IntegratorInfo& info = tb::integratorInfo(GetParam());
    std::map<std::string, std::set<PartKind>> owners;  // key -> parts that declare it, in any integrator
    for (const auto& other : tb::integratorRegistry())
        for (const auto& part : other.parts)
            for (const auto& c : part.choices) owners[c.key].insert(part.kind);
    for (const auto& p : info.params) {
        const auto o = owners.find(p.name);
        if (o == owners.end()) continue;
        for (PartKind kind : o->second) {
            const tb::Part& part = tb::partOf(info, kind);
            if (kind == PartKind::LightChoice || kind == PartKind::LightPaths) continue;  // their own tests
            EXPECT_TRUE(part.applies && choiceOf(part, p.name))
                << info.name << ": its ParamSpecs hold '" << p.name << "', a switch of part " << tb::partName(kind)
                << " elsewhere, but its declaration of that part does not list it";
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Registry, Parts, testing::ValuesIn(tb::integratorNames()),
                         [](const testing::TestParamInfo<std::string>& i) { return i.param; });

// The form RegisterIntegrator demands before an integrator joins (it stops the
// program otherwise): all five parts once, a reason where one does not apply.
TEST(PartsProblem, NamesWhatTheDeclarationLacks) {
    tb::IntegratorInfo info = tb::integratorInfo("ptmis");
    EXPECT_EQ(tb::partsProblem(info), "");
    info.parts.pop_back();
    EXPECT_NE(tb::partsProblem(info).find("part media declared 0 times"), std::string::npos) << tb::partsProblem(info);
    info.parts.push_back(tb::notApplicable(PartKind::Media, ""));
    EXPECT_NE(tb::partsProblem(info).find("part media does not apply: say why"), std::string::npos) << tb::partsProblem(info);
    info.parts.back() = tb::appliesPart(PartKind::Media, {{"majorant", {}}});
    EXPECT_NE(tb::partsProblem(info).find("without a key or values"), std::string::npos) << tb::partsProblem(info);
    info.parts.back() = tb::notApplicable(PartKind::Media, "surfaces only");
    info.parts.push_back(tb::samplerPart());
    EXPECT_NE(tb::partsProblem(info).find("part sampler declared 2 times"), std::string::npos) << tb::partsProblem(info);
}

// The sidecar's "parts" (partsUsed): one value per kind, the run's switches,
// and where the integrator ran another light choice than asked.
TEST(PartsUsed, NamesTheSwitchesTheRunUsed) {
    const tb::IntegratorInfo& bdpt = tb::integratorInfo("bdpt");
    const tb::ParamMap params = tb::validatedParams("bdpt", tb::ParamMap::fromStrings({"mis=power"}));
    tb::IntegratorStats stats;
    stats.text["light_sampler"] = "power";
    const auto used = tb::partsUsed(bdpt, params, tb::SamplerKind::Sobol, false, stats);
    const std::vector<std::pair<std::string, std::string>> want = {{"light_choice", "spatial (ran power)"},
                                                                   {"light_paths", "image"},
                                                                   {"sampler", "sobol"},
                                                                   {"mis", "mis=power vmis=true emission=footprint"},
                                                                   {"media", "no"}};
    EXPECT_EQ(used, want);
    const auto pt = tb::partsUsed(tb::integratorInfo("pt"), tb::validatedParams("pt", {}), tb::SamplerKind::Independent, true, {});
    EXPECT_EQ(pt[1].second, "-");
    EXPECT_EQ(pt[4].second, "yes majorant=grid");
}

}  // namespace
