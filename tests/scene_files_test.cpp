// The committed scene files against scenes/README.md (its counts table) and the
// decisions of shared/SCENES.md, and the cloud volumes against their format.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/input/parser.h"
#include "core/scene/scene.h"

using namespace tb;

namespace {

const std::string kScenes = std::string(TESTBED_SOURCE_DIR) + "/scenes/";

struct Counts {
    int quads = -1, spheres = -1, luminaires = -1;
};

std::string trim(const std::string& s) {
    const auto b = s.find_first_not_of(" \t\r");
    if (b == std::string::npos) return {};
    return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

// Rows "| file | quads | spheres | luminaires |" of the README's counts table.
std::map<std::string, Counts> readCountsTable() {
    std::ifstream f(kScenes + "README.md");
    EXPECT_TRUE(f) << "cannot open scenes/README.md";
    std::map<std::string, Counts> rows;
    std::string line;
    bool inTable = false;
    while (std::getline(f, line)) {
        line = trim(line);
        if (line.rfind("| file | quads | spheres | luminaires |", 0) == 0) {
            inTable = true;
            continue;
        }
        if (!inTable) continue;
        if (line.empty() || line[0] != '|') break;  // end of the table
        std::vector<std::string> cells;
        std::stringstream ss(line.substr(1));
        std::string cell;
        while (std::getline(ss, cell, '|')) cells.push_back(trim(cell));
        if (cells.size() < 4 || cells[0].find("---") != std::string::npos) continue;
        Counts c;
        c.quads = std::stoi(cells[1]);
        c.spheres = std::stoi(cells[2]);
        c.luminaires = std::stoi(cells[3]);
        EXPECT_TRUE(rows.emplace(cells[0], c).second) << "duplicate row " << cells[0];
    }
    return rows;
}

Vec3 frontNormal(const QuadDesc& q) { return cross(q.v[1] - q.v[0], q.v[2] - q.v[0]); }
Vec3 centroid(const QuadDesc& q) { return (q.v[0] + q.v[1] + q.v[2] + q.v[3]) * 0.25f; }
double quadArea(const QuadDesc& q) {
    return 0.5 * (length(cross(q.v[1] - q.v[0], q.v[2] - q.v[0])) + length(cross(q.v[2] - q.v[0], q.v[3] - q.v[0])));
}

const QuadDesc& onlyLuminaire(const SceneDesc& d) {
    const QuadDesc* found = nullptr;
    for (const auto& q : d.quads)
        if (q.material.type == MaterialType::Luminaire) {
            EXPECT_EQ(found, nullptr) << "more than one luminaire";
            found = &q;
        }
    if (!found) throw std::runtime_error("no luminaire quad");
    return *found;
}

std::vector<uint8_t> readBytes(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    EXPECT_TRUE(f) << "cannot open " << path;
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

uint32_t le32(const std::vector<uint8_t>& b, size_t o) {
    return uint32_t(b[o]) | uint32_t(b[o + 1]) << 8 | uint32_t(b[o + 2]) << 16 | uint32_t(b[o + 3]) << 24;
}

}  // namespace

TEST(SceneFiles, TableListsEveryFile) {
    const auto rows = readCountsTable();
    std::set<std::string> want = {"table.quad", "chair.geom", "tableAndChairs.geom", "cloud.geom", "cloud64.geom",
                                  "cloud_small.geom"};
    for (int i = 0; i <= 10; ++i) want.insert("scene" + std::to_string(i) + ".geom");
    std::set<std::string> got;
    for (const auto& [name, c] : rows) got.insert(name);
    EXPECT_EQ(got, want);
    EXPECT_EQ(rows.size(), 17u);
}

TEST(SceneFiles, CountsMatchTheTable) {
    const auto rows = readCountsTable();
    ASSERT_FALSE(rows.empty());
    for (const auto& [name, c] : rows) {
        SCOPED_TRACE(name);
        const SceneDesc d = parseSceneFile(kScenes + name);
        EXPECT_EQ(int(d.quads.size()), c.quads);
        EXPECT_EQ(int(d.spheres.size()), c.spheres);
        EXPECT_EQ(d.luminaireCount(), c.luminaires);
    }
}

TEST(SceneFiles, EmbreeScenesMatchTheTable) {
    const auto rows = readCountsTable();
    ASSERT_FALSE(rows.empty());
    std::map<std::string, SceneFeatures> features;
    for (const auto& [name, c] : rows) {
        SCOPED_TRACE(name);
        const Scene scene(parseSceneFile(kScenes + name));
        EXPECT_EQ(scene.primitiveCount(), c.quads + c.spheres);
        EXPECT_EQ(scene.lightCount(), c.luminaires);  // every file's luminaires have Le > 0
        EXPECT_EQ(scene.features().luminaires, c.luminaires);
        EXPECT_EQ(scene.features().spheres, c.spheres > 0);
        // One 'v' line in each cloud scene, none elsewhere.
        EXPECT_EQ(scene.features().media, name.rfind("cloud", 0) == 0);
        EXPECT_EQ(scene.media().size(), name.rfind("cloud", 0) == 0 ? 1u : 0u);
        features[name] = scene.features();
    }
    EXPECT_TRUE(features["scene2.geom"].mirrors);
    EXPECT_FALSE(features["scene2.geom"].dielectrics);
    EXPECT_TRUE(features["scene5.geom"].dielectrics);
    EXPECT_TRUE(features["scene5.geom"].spheres);
    EXPECT_FALSE(features["scene5.geom"].mirrors);
    EXPECT_FALSE(features["scene3.geom"].mirrors);
    EXPECT_FALSE(features["scene3.geom"].dielectrics);
    EXPECT_FALSE(features["scene3.geom"].spheres);
    EXPECT_FALSE(features["scene3.geom"].specular());
    EXPECT_TRUE(features["scene8.geom"].multipleLights());
}

TEST(SceneDecisions, Scene0IsAFurnace) {
    const SceneDesc d = parseSceneFile(kScenes + "scene0.geom");
    ASSERT_EQ(d.quads.size(), 6u);
    EXPECT_TRUE(d.spheres.empty());
    for (const auto& q : d.quads) {
        EXPECT_EQ(q.material.type, MaterialType::Luminaire) << "line " << q.line;
        EXPECT_EQ(q.material.R, 0.5f) << "line " << q.line;
        EXPECT_EQ(q.material.Le, 0.25f) << "line " << q.line;
    }
}

TEST(SceneDecisions, RoomQuadsFaceInward) {
    // Room of scenes 0-5: x, z in [-3, 3], y in [0, 3]; its six quads are the
    // ones with area >= 18 m^2 (walls 18, floor and ceiling 36).
    const Vec3 centre{0, 1.5f, 0};
    for (int i = 0; i <= 5; ++i) {
        const std::string name = "scene" + std::to_string(i) + ".geom";
        SCOPED_TRACE(name);
        const SceneDesc d = parseSceneFile(kScenes + name);
        int room = 0;
        double roomArea = 0;
        for (const auto& q : d.quads) {
            if (quadArea(q) < 18 - 1e-4) continue;
            ++room;
            roomArea += quadArea(q);
            EXPECT_GT(dot(frontNormal(q), centre - centroid(q)), 0) << "line " << q.line << " faces outward";
            for (const auto& v : q.v) {
                EXPECT_LE(std::fabs(v.x), 3.0f);
                EXPECT_LE(std::fabs(v.z), 3.0f);
                EXPECT_GE(v.y, 0.0f);
                EXPECT_LE(v.y, 3.0f);
            }
        }
        EXPECT_EQ(room, 6);
        EXPECT_NEAR(roomArea, 2 * 36 + 4 * 18, 1e-3);  // a closed 6 x 6 x 3 box
    }
}

TEST(SceneDecisions, Scene1And2Materials) {
    for (const char* name : {"scene1.geom", "scene2.geom"}) {
        SCOPED_TRACE(name);
        const SceneDesc d = parseSceneFile(kScenes + name);
        for (const auto& q : d.quads) {
            const Vec3 c = centroid(q);
            if (c.y == 3.0f) {  // ceiling: the scene-1 emitter, l 0.5 0.5
                EXPECT_EQ(q.material.type, MaterialType::Luminaire);
                EXPECT_EQ(q.material.R, 0.5f);
                EXPECT_EQ(q.material.Le, 0.5f);
            } else if (c.y == 0.0f && std::string(name) == "scene2.geom") {  // floor: mirror s 0.5
                EXPECT_EQ(q.material.type, MaterialType::Mirror);
                EXPECT_EQ(q.material.R, 0.5f);
            } else {
                EXPECT_EQ(q.material.type, MaterialType::Diffuse);
                EXPECT_EQ(q.material.R, 0.5f);
            }
        }
    }
}

TEST(SceneDecisions, Scene3And4FixturesHaveEqualPower) {
    const SceneDesc s3 = parseSceneFile(kScenes + "scene3.geom");
    const SceneDesc s4 = parseSceneFile(kScenes + "scene4.geom");
    const QuadDesc& f3 = onlyLuminaire(s3);
    const QuadDesc& f4 = onlyLuminaire(s4);
    EXPECT_NEAR(quadArea(f3), 1.0, 1e-6);
    EXPECT_NEAR(quadArea(f4), 0.01, 1e-8);
    EXPECT_EQ(f3.material.Le, 18.0f);
    EXPECT_EQ(f4.material.Le, 1800.0f);
    EXPECT_EQ(f3.material.R, 0.7f);
    EXPECT_EQ(f4.material.R, 0.7f);
    // Equal power Le * pi * A: 18 x 1 = 1800 x 0.01 (float areas: 1e-5 relative).
    EXPECT_NEAR(f3.material.Le * quadArea(f3), f4.material.Le * quadArea(f4), 18 * 1e-5);
    for (const QuadDesc* f : {&f3, &f4}) {
        const Vec3 n = normalize(frontNormal(*f));
        EXPECT_NEAR(n.x, 0, 1e-6);
        EXPECT_NEAR(n.y, -1, 1e-6);  // facing down
        EXPECT_NEAR(n.z, 0, 1e-6);
        const Vec3 c = centroid(*f);
        EXPECT_NEAR(c.x, 0, 1e-6);
        EXPECT_NEAR(c.y, 2.8, 1e-6);
        EXPECT_NEAR(c.z, 0, 1e-6);
        // Square: equal diagonals, equal sides.
        EXPECT_NEAR(length(f->v[2] - f->v[0]), length(f->v[3] - f->v[1]), 1e-6);
        EXPECT_NEAR(length(f->v[1] - f->v[0]), length(f->v[2] - f->v[1]), 1e-6);
    }
    // scene4 is scene3 with only the fixture changed.
    ASSERT_EQ(s3.quads.size(), s4.quads.size());
    for (size_t i = 0; i < s3.quads.size(); ++i) {
        if (s3.quads[i].material.type == MaterialType::Luminaire) continue;
        for (int k = 0; k < 4; ++k) {
            EXPECT_EQ(s3.quads[i].v[k].x, s4.quads[i].v[k].x);
            EXPECT_EQ(s3.quads[i].v[k].y, s4.quads[i].v[k].y);
            EXPECT_EQ(s3.quads[i].v[k].z, s4.quads[i].v[k].z);
        }
        EXPECT_EQ(s3.quads[i].material.R, s4.quads[i].material.R);
    }
    // scene3 materials: floor d 0.3, walls and ceiling d 0.7.
    for (const auto& q : s3.quads) {
        if (q.material.type == MaterialType::Luminaire) continue;
        EXPECT_EQ(q.material.type, MaterialType::Diffuse);
        EXPECT_EQ(q.material.R, centroid(q).y == 0.0f ? 0.3f : 0.7f) << "line " << q.line;
    }
}

TEST(SceneDecisions, Scene5GlassSphere) {
    const SceneDesc d = parseSceneFile(kScenes + "scene5.geom");
    ASSERT_EQ(d.spheres.size(), 1u);
    const SphereDesc& s = d.spheres[0];
    EXPECT_EQ(s.center.x, 0.0f);
    EXPECT_EQ(s.center.y, 1.0f);
    EXPECT_EQ(s.center.z, 0.0f);
    EXPECT_EQ(s.radius, 1.0f);
    EXPECT_EQ(s.material.type, MaterialType::Dielectric);
    EXPECT_EQ(s.material.eta, 1.5f);
    // Tangent to the floor y = 0 at the origin.
    EXPECT_EQ(s.center.y - s.radius, 0.0f);
    // The quads are scene3's.
    const SceneDesc s3 = parseSceneFile(kScenes + "scene3.geom");
    ASSERT_EQ(d.quads.size(), s3.quads.size());
    for (size_t i = 0; i < d.quads.size(); ++i) {
        EXPECT_EQ(d.quads[i].material.type, s3.quads[i].material.type);
        EXPECT_EQ(d.quads[i].material.Le, s3.quads[i].material.Le);
        for (int k = 0; k < 4; ++k) EXPECT_EQ(d.quads[i].v[k].y, s3.quads[i].v[k].y);
    }
}

TEST(SceneDecisions, LuminairesFaceDown) {
    // Every luminaire quad except scene0's faces -y.
    for (const char* name : {"scene1.geom", "scene2.geom", "scene3.geom", "scene4.geom", "scene5.geom", "scene6.geom",
                             "scene7.geom", "scene8.geom", "scene9.geom", "scene10.geom"}) {
        SCOPED_TRACE(name);
        const SceneDesc d = parseSceneFile(kScenes + name);
        int n = 0;
        for (const auto& q : d.quads)
            if (q.material.type == MaterialType::Luminaire) {
                ++n;
                const Vec3 nn = normalize(frontNormal(q));
                EXPECT_NEAR(nn.y, -1, 1e-6) << "line " << q.line;
            }
        EXPECT_EQ(n, d.luminaireCount());
    }
}

// ---------------------------------------------------------------- clouds

TEST(Clouds, HeaderAndSize) {
    for (uint32_t n : {64u, 128u}) {
        SCOPED_TRACE(n);
        const auto b = readBytes(kScenes + "volume/cloud." + std::to_string(n));
        ASSERT_EQ(b.size(), 12 + size_t(n) * n * n);
        EXPECT_EQ(le32(b, 0), n);
        EXPECT_EQ(le32(b, 4), n);
        EXPECT_EQ(le32(b, 8), n);
    }
}

TEST(Clouds, Cloud64IsTheBoxFilterOfCloud128) {
    // README: each 64^3 voxel is the mean of its 8 children, rounded to nearest
    // with halves rounded up, (sum + 4) div 8; layout x fastest, then y, then z.
    const auto hi = readBytes(kScenes + "volume/cloud.128");
    const auto lo = readBytes(kScenes + "volume/cloud.64");
    ASSERT_EQ(hi.size(), 12u + 128u * 128u * 128u);
    ASSERT_EQ(lo.size(), 12u + 64u * 64u * 64u);
    auto at = [&](int x, int y, int z) { return int(hi[12 + (size_t(z) * 128 + y) * 128 + x]); };
    size_t mismatches = 0, halves = 0, inexact = 0, nonzeroHi = 0;
    for (size_t i = 12; i < hi.size(); ++i) nonzeroHi += hi[i] != 0;
    for (int z = 0; z < 64; ++z)
        for (int y = 0; y < 64; ++y)
            for (int x = 0; x < 64; ++x) {
                int sum = 0;
                for (int k = 0; k < 8; ++k) sum += at(2 * x + (k & 1), 2 * y + (k >> 1 & 1), 2 * z + (k >> 2));
                const int want = (sum + 4) / 8;
                const int got = lo[12 + (size_t(z) * 64 + y) * 64 + x];
                mismatches += got != want;
                halves += sum % 8 == 4;
                inexact += sum % 8 != 0;
            }
    EXPECT_EQ(mismatches, 0u);
    // The rounding rule is exercised: many means are inexact, and many are exact
    // halves (where half-up differs from truncation and from half-to-even).
    EXPECT_GT(inexact, 1000u);
    EXPECT_GT(halves, 100u);
    // README: "about 5.6 % of the voxels are non-zero"; border voxels are empty.
    const double frac = double(nonzeroHi) / (128.0 * 128 * 128);
    EXPECT_GT(frac, 0.05);
    EXPECT_LT(frac, 0.062);
    for (int a = 0; a < 128; ++a)
        for (int b = 0; b < 128; ++b) {
            EXPECT_EQ(at(0, a, b) | at(127, a, b) | at(a, 0, b) | at(a, 127, b) | at(a, b, 0) | at(a, b, 127), 0)
                << a << "," << b;
            if (HasFailure()) return;
        }
}
