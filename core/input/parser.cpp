#include "core/input/parser.h"

#include "core/input/cloud.h"

#include <cerrno>
#include <cstring>
#include <cfloat>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <vector>

namespace tb {

int SceneDesc::luminaireCount() const {
    int n = 0;
    for (const auto& q : quads) n += q.material.type == MaterialType::Luminaire;
    for (const auto& s : spheres) n += s.material.type == MaterialType::Luminaire;
    return n;
}

namespace {

[[noreturn]] void fail(const std::string& file, int line, const std::string& what) {
    throw ParseError(file + ":" + std::to_string(line) + ": " + what);
}

std::vector<std::string> tokenize(const std::string& line) {
    std::vector<std::string> out;
    std::istringstream in(line);
    std::string tok;
    while (in >> tok) out.push_back(tok);
    return out;
}

// Starts like a number, or is a spelling of NaN/Inf (rejected later as non-finite).
bool isNumberToken(const std::string& tok) {
    const char c = tok[0];
    if ((c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.') return true;
    std::string low;
    for (char ch : tok) low += char(std::tolower((unsigned char)ch));
    return low == "nan" || low == "inf" || low == "infinity";
}

class LineParser {
public:
    LineParser(const std::string& file, int line, std::vector<std::string> toks)
        : file_(file), line_(line), toks_(std::move(toks)) {}

    // Numbers from position `pos` up to the material letter.
    std::vector<float> numbers(size_t& pos, size_t expected, const char* what) {
        std::vector<float> v;
        while (pos < toks_.size() && isNumberToken(toks_[pos])) v.push_back(number(toks_[pos++]));
        if (v.size() != expected) {
            std::ostringstream m;
            m << what << " needs " << expected << " numbers, got " << v.size();
            if (pos < toks_.size()) m << " before '" << toks_[pos] << "'";
            fail(file_, line_, m.str());
        }
        return v;
    }

    Material material(size_t pos) {
        if (pos >= toks_.size()) fail(file_, line_, "missing material (expected d R, s R, t ETA or l R Le)");
        const std::string& m = toks_[pos++];
        Material mat;
        size_t count = 0;
        if (m == "d") mat.type = MaterialType::Diffuse, count = 1;
        else if (m == "s") mat.type = MaterialType::Mirror, count = 1;
        else if (m == "t") mat.type = MaterialType::Dielectric, count = 1;
        else if (m == "l") mat.type = MaterialType::Luminaire, count = 2;
        else if (isNumberToken(m)) fail(file_, line_, "too many numbers: '" + m + "' where the material letter (d, s, t or l) was expected");
        else fail(file_, line_, "unknown material '" + m + "' (expected d, s, t or l)");
        std::vector<float> v;
        while (pos < toks_.size() && isNumberToken(toks_[pos])) v.push_back(number(toks_[pos++]));
        if (pos < toks_.size()) fail(file_, line_, "unexpected '" + toks_[pos] + "' after the material");
        if (v.size() != count)
            fail(file_, line_, "material '" + m + "' needs " + std::to_string(count) + " number" + (count > 1 ? "s" : "") +
                                   ", got " + std::to_string(v.size()));
        if (mat.type == MaterialType::Dielectric) {
            if (!(v[0] > 0)) fail(file_, line_, "refractive index must be > 0, got " + toks_[pos - 1]);
            mat.eta = v[0];
        } else {
            if (v[0] < 0 || v[0] > 1) fail(file_, line_, "reflectance must be in [0, 1], got " + std::to_string(v[0]));
            mat.R = v[0];
            if (count == 2) {
                if (v[1] < 0) fail(file_, line_, "emitted radiance must be >= 0, got " + std::to_string(v[1]));
                mat.Le = v[1];
            }
        }
        return mat;
    }

    float number(const std::string& tok) {
        const char* b = tok.data();
        const char* e = b + tok.size();
        if (*b == '+') ++b;
        double d = 0;
        auto [ptr, ec] = std::from_chars(b, e, d);
        if (ec == std::errc::result_out_of_range) fail(file_, line_, "number '" + tok + "' is out of range");
        if (ec != std::errc() || ptr != e) fail(file_, line_, "'" + tok + "' is not a number");
        if (!std::isfinite(d)) fail(file_, line_, "'" + tok + "' is not a finite number");
        if (std::fabs(d) > FLT_MAX) fail(file_, line_, "number '" + tok + "' overflows a float");
        return static_cast<float>(d);
    }

    const std::vector<std::string>& tokens() const { return toks_; }

private:
    const std::string& file_;
    int line_;
    std::vector<std::string> toks_;
};

void checkQuad(const QuadDesc& q, const std::string& file, int line) {
    // Newell's normal: robust for any planar polygon, sign = right-handed order.
    Vec3 n{};
    for (int i = 0; i < 4; ++i) {
        const Vec3 a = q.v[i], b = q.v[(i + 1) % 4];
        n += Vec3{(a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x), (a.x - b.x) * (a.y + b.y)};
    }
    const float diag = std::max(length(q.v[2] - q.v[0]), length(q.v[3] - q.v[1]));
    const float area = 0.5f * length(n);
    if (!(diag > 0) || !(area > 1e-10f * diag * diag))
        fail(file, line, "degenerate quad (zero area)");
    const Vec3 nn = normalize(n);
    const Vec3 c = (q.v[0] + q.v[1] + q.v[2] + q.v[3]) * 0.25f;
    for (int i = 0; i < 4; ++i)
        if (!(length(q.v[(i + 1) % 4] - q.v[i]) > 1e-6f * diag))
            fail(file, line, "degenerate quad: vertices " + std::to_string(i + 1) + " and " + std::to_string((i + 1) % 4 + 1) +
                                 " coincide (a quad needs four distinct corners)");
    for (int i = 0; i < 4; ++i) {
        const float dist = std::fabs(dot(q.v[i] - c, nn));
        if (dist > kPlanarityTolerance * diag)
            fail(file, line, "non-planar quad: vertex " + std::to_string(i + 1) + " is " + std::to_string(dist) +
                                 " from the plane (tolerance 1e-4 x diagonal = " + std::to_string(kPlanarityTolerance * diag) + ")");
    }
    for (int i = 0; i < 4; ++i) {
        const Vec3 e0 = q.v[(i + 1) % 4] - q.v[i], e1 = q.v[(i + 2) % 4] - q.v[(i + 1) % 4];
        if (dot(cross(e0, e1), nn) < -1e-6f * diag * diag)
            fail(file, line, "non-convex quad (or vertices not in order) at vertex " + std::to_string((i + 1) % 4 + 1));
    }
}

// `v x0 y0 z0 x1 y1 z1 GRID SIGMA_T ALBEDO G`. GRID is `const` or a
// cloud file relative to the scene file's folder (core/input/cloud.h).
MediumDesc parseVolumeLine(LineParser& lp, const std::string& file, int line) {
    const auto& toks = lp.tokens();
    size_t pos = 1;
    const auto b = lp.numbers(pos, 6, "volume 'v'");
    MediumDesc m;
    m.lo = {b[0], b[1], b[2]}, m.hi = {b[3], b[4], b[5]};
    m.line = line;
    for (int a = 0; a < 3; ++a)
        if (!(m.lo[a] < m.hi[a])) fail(file, line, "volume box needs x0 < x1, y0 < y1 and z0 < z1");
    if (pos >= toks.size()) fail(file, line, "volume 'v' needs a GRID (a cloud file or 'const') after the box");
    m.grid = toks[pos++];
    const auto v = lp.numbers(pos, 3, "volume 'v' after GRID (SIGMA_T ALBEDO G)");
    if (pos < toks.size()) fail(file, line, "unexpected '" + toks[pos] + "' after G");
    m.sigmaT = v[0], m.albedo = v[1], m.g = v[2];
    if (!(m.sigmaT >= 0)) fail(file, line, "SIGMA_T must be >= 0, got " + std::to_string(m.sigmaT));
    if (!(m.albedo >= 0 && m.albedo <= 1)) fail(file, line, "ALBEDO must be in [0, 1], got " + std::to_string(m.albedo));
    if (!(m.g > -1 && m.g < 1)) fail(file, line, "Henyey-Greenstein G must be in (-1, 1), got " + std::to_string(m.g));
    if (m.grid != "const") {
        const std::filesystem::path dir = std::filesystem::path(file).parent_path();
        const std::string path = (dir / m.grid).string();
        try {
            Cloud c = readCloud(path);
            m.nx = c.nx, m.ny = c.ny, m.nz = c.nz;
            m.density = std::move(c.density);
        } catch (const CloudError& e) {
            fail(file, line, std::string("volume grid: ") + e.what());
        }
        m.grid = path;
    }
    return m;
}

// Boxes may touch but not overlap (a point in two media is ambiguous).
void checkVolumesDisjoint(const std::vector<MediumDesc>& media, const std::string& file) {
    for (size_t i = 0; i < media.size(); ++i)
        for (size_t j = 0; j < i; ++j) {
            bool overlap = true;
            for (int a = 0; a < 3; ++a) overlap &= media[i].lo[a] < media[j].hi[a] && media[j].lo[a] < media[i].hi[a];
            if (overlap)
                fail(file, media[i].line, "volume box overlaps the one on line " + std::to_string(media[j].line));
        }
}

}  // namespace

SceneDesc parseSceneText(const std::string& text, const std::string& file) {
    SceneDesc desc;
    desc.path = file;
    // Binary check over the whole file first, so a binary file is reported as
    // such (at the line of its first control byte) and not as a syntax error.
    {
        int l = 1;
        for (unsigned char ch : text) {
            if (ch == '\n') ++l;
            else if (ch == 0 || (ch < 0x20 && ch != '\t' && ch != '\r' && ch != '\f' && ch != '\v') || ch == 0x7f) {
                char buf[8];
                std::snprintf(buf, sizeof buf, "0x%02x", ch);
                fail(file, l, std::string("binary or non-text file (byte ") + buf + "); expected a text scene file");
            }
        }
    }
    std::istringstream in(text);
    std::string raw;
    int lineNo = 0;
    while (std::getline(in, raw)) {
        ++lineNo;
        std::string line = raw;
        if (auto h = line.find('#'); h != std::string::npos) line.resize(h);
        if (auto s = line.find("//"); s != std::string::npos) line.resize(s);
        auto toks = tokenize(line);
        if (toks.empty()) continue;
        LineParser lp(file, lineNo, toks);
        const std::string& kind = toks[0];
        size_t pos = 1;
        if (kind == "q") {
            QuadDesc q;
            const auto v = lp.numbers(pos, 12, "quad 'q'");
            for (int i = 0; i < 4; ++i) q.v[i] = {v[3 * i], v[3 * i + 1], v[3 * i + 2]};
            q.material = lp.material(pos);
            q.line = lineNo;
            checkQuad(q, file, lineNo);
            desc.quads.push_back(q);
        } else if (kind == "s") {
            SphereDesc s;
            const auto v = lp.numbers(pos, 4, "sphere 's'");
            s.center = {v[0], v[1], v[2]};
            s.radius = v[3];
            if (!(s.radius > 0)) fail(file, lineNo, "sphere radius must be > 0, got " + toks[4]);
            s.material = lp.material(pos);
            s.line = lineNo;
            desc.spheres.push_back(s);
        } else if (kind == "v") {
            desc.media.push_back(parseVolumeLine(lp, file, lineNo));
        } else {
            fail(file, lineNo, "unknown primitive '" + kind + "' (expected 'q' quad, 's' sphere or 'v' volume)");
        }
    }
    checkVolumesDisjoint(desc.media, file);
    if (desc.quads.empty() && desc.spheres.empty())
        fail(file, lineNo, "no primitives (expected at least one 'q' or 's' line)");
    return desc;
}

SceneDesc parseSceneFile(const std::string& path, uint64_t maxBytes) {
    std::string text;
    try {
        text = readInputFile(path, "scene file", maxBytes);
    } catch (const InputFileError& e) {
        throw ParseError(path + ":0: " + e.reason());
    }
    return parseSceneText(text, path);
}

std::string resolveScenePath(const std::string& name) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (fs::exists(name, ec)) return name;
    // A bare name ("scene4") means the .geom file.
    const bool bare = !name.empty() && !fs::path(name).has_extension();
    if (bare && fs::exists(name + ".geom", ec)) return name + ".geom";
#ifdef TESTBED_SCENE_DIR
    const fs::path p = fs::path(TESTBED_SCENE_DIR) / name;
    if (fs::exists(p, ec)) return p.string();
    if (bare && fs::exists(p.string() + ".geom", ec)) return p.string() + ".geom";
    throw ParseError(name + ":0: no such scene file (looked here and in " TESTBED_SCENE_DIR ")");
#else
    throw ParseError(name + ":0: no such scene file");
#endif
}

}  // namespace tb
