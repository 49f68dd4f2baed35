// The method's own parameters (pt's or bdpt's) picked out of a chain
// integrator's validated ones, for the method it runs on.
#pragma once

#include <vector>

#include "core/render/params.h"

namespace tb {

inline ParamMap methodParams(const ParamMap& all, const std::vector<ParamSpec>& method) {
    ParamMap m;
    for (const ParamSpec& s : method)
        if (const auto it = all.values().find(s.name); it != all.values().end()) m.set(s.name, it->second);
    return m;
}

}  // namespace tb
