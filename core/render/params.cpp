#include "core/render/params.h"

#include <charconv>
#include <cstdlib>

namespace tb {

ParamMap ParamMap::fromStrings(const std::vector<std::string>& kv) {
    ParamMap m;
    for (const auto& s : kv) {
        const auto eq = s.find('=');
        if (eq == std::string::npos || eq == 0) throw ParamError("--param '" + s + "': expected key=value");
        const std::string k = s.substr(0, eq);
        if (m.values_.count(k)) throw ParamError("--param '" + k + "' given twice");
        m.values_[k] = s.substr(eq + 1);
    }
    return m;
}

void ParamMap::validate(const std::string& owner, const std::vector<ParamSpec>& spec) {
    for (const auto& [k, v] : values_) {
        bool known = false;
        for (const auto& p : spec) known |= p.name == k;
        if (!known) {
            std::string valid;
            for (const auto& p : spec) valid += (valid.empty() ? "" : ", ") + p.name;
            throw ParamError("unknown parameter '" + k + "' for integrator '" + owner + "' (valid: " +
                             (valid.empty() ? "none" : valid) + ")");
        }
    }
    for (const auto& p : spec)
        if (!values_.count(p.name)) values_[p.name] = p.defaultValue;
    // Type-check now, so a bad value fails before rendering starts.
    for (const auto& p : spec) {
        const std::string& d = p.defaultValue;
        if (d == "true" || d == "false") (void)getBool(p.name);
        else if (!d.empty() && (std::isdigit((unsigned char)d[0]) || d[0] == '-')) (void)getFloat(p.name);
    }
}

const std::string& ParamMap::raw(const std::string& k) const {
    const auto it = values_.find(k);
    if (it == values_.end()) throw ParamError("parameter '" + k + "' is not set");
    return it->second;
}

bool ParamMap::getBool(const std::string& k) const {
    const std::string& v = raw(k);
    if (v == "true" || v == "1" || v == "on" || v == "yes") return true;
    if (v == "false" || v == "0" || v == "off" || v == "no") return false;
    throw ParamError("parameter '" + k + "': expected true or false, got '" + v + "'");
}

int ParamMap::getInt(const std::string& k) const {
    const std::string& v = raw(k);
    int x = 0;
    auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
    if (ec != std::errc() || p != v.data() + v.size()) throw ParamError("parameter '" + k + "': expected an integer, got '" + v + "'");
    return x;
}

float ParamMap::getFloat(const std::string& k) const {
    const std::string& v = raw(k);
    char* end = nullptr;
    const float x = std::strtof(v.c_str(), &end);
    if (v.empty() || *end != '\0') throw ParamError("parameter '" + k + "': expected a number, got '" + v + "'");
    return x;
}

std::string ParamMap::getString(const std::string& k) const { return raw(k); }

}  // namespace tb
