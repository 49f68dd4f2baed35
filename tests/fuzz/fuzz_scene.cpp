// libFuzzer target: the scene parser (core/input/parser.h) on arbitrary bytes. A
// well-formed scene or a ParseError are the only allowed outcomes; anything
// else (another exception, a crash, a sanitizer report, a leak) is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/input/parser.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    try {
        const tb::SceneDesc d = tb::parseSceneText(text, "fuzz.geom");
        // A returned scene keeps the parser's promises.
        if (d.quads.empty() && d.spheres.empty()) __builtin_trap();
        for (const auto& s : d.spheres)
            if (!(s.radius > 0)) __builtin_trap();
    } catch (const tb::ParseError& e) {
        // Every message starts "fuzz.geom:LINE: ".
        if (std::string(e.what()).rfind("fuzz.geom:", 0) != 0) __builtin_trap();
    }
    return 0;
}
