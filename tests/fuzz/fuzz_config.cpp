// libFuzzer target: the experiment config reader
// (experiments/experiment_config.h) on arbitrary bytes, [quick] applied when
// present: a config, or a std::runtime_error "fuzz.toml:LINE: ...".
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "experiments/experiment_config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    try {
        const tb::ExperimentConfig c = tb::parseExperimentConfig(text, "fuzz.toml");
        (void)tb::applyQuick(c);
    } catch (const std::runtime_error& e) {
        if (std::string(e.what()).rfind("fuzz.toml:", 0) != 0) __builtin_trap();
    }
    return 0;
}
