// Strict reader for the workshop's .geom/.quad format. Every malformed input
// is a ParseError whose message starts "file:line: " and says what was expected.
#pragma once

#include <stdexcept>
#include <string>

#include "core/input/input_file.h"
#include "core/input/scene_desc.h"

namespace tb {

struct ParseError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// Non-planar tolerance: every vertex within 1e-4 x (longest diagonal) of the
// quad's best-fit (Newell) plane.
inline constexpr float kPlanarityTolerance = 1e-4f;

SceneDesc parseSceneText(const std::string& text, const std::string& fileName);
// The file must be a regular file of at most maxBytes (core/input/input_file.h);
// otherwise a ParseError "path:0: why".
SceneDesc parseSceneFile(const std::string& path, uint64_t maxBytes = kDefaultMaxInputBytes);

// `name` as given if it exists, else in the project's scenes/ folder
// (TESTBED_SCENE_DIR, compiled in); a name without extension may omit .geom.
// Throws ParseError if none exists.
std::string resolveScenePath(const std::string& name);

}  // namespace tb
