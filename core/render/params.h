// Integrator parameters from `--param key=value`. Each integrator declares its
// keys (name, default, help); any other key is an error listing the valid ones
// (as pbrt's ReportUnused and Tungsten's factory do).
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace tb {

struct ParamSpec {
    std::string name;
    std::string defaultValue;
    std::string help;
};

struct ParamError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

class ParamMap {
public:
    ParamMap() = default;
    // Parses "key=value" strings; a missing '=' or duplicate key is an error.
    static ParamMap fromStrings(const std::vector<std::string>& kv);
    void set(const std::string& k, const std::string& v) { values_[k] = v; }
    // Checks every key against the spec and fills in defaults.
    void validate(const std::string& owner, const std::vector<ParamSpec>& spec);

    bool getBool(const std::string& k) const;
    int getInt(const std::string& k) const;
    float getFloat(const std::string& k) const;
    std::string getString(const std::string& k) const;
    const std::map<std::string, std::string>& values() const { return values_; }

private:
    const std::string& raw(const std::string& k) const;
    std::map<std::string, std::string> values_;
};

// The keys of `method` picked out of another integrator's validated
// parameters: the method it runs on (pssmlt on pt, mmlt on bdpt, vcm's
// unmerged passes on bdpt).
inline ParamMap methodParams(const ParamMap& all, const std::vector<ParamSpec>& method) {
    ParamMap m;
    for (const ParamSpec& s : method)
        if (const auto it = all.values().find(s.name); it != all.values().end()) m.set(s.name, it->second);
    return m;
}

}  // namespace tb
