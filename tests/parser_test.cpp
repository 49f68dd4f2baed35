// Strict .geom/.quad reader (core/input/parser.h): every malformed input must raise a
// ParseError whose message starts "file:line: " and says what was expected, and
// every well-formed input must come back with exactly the values in the text.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/input/parser.h"

namespace fs = std::filesystem;
using namespace tb;

namespace {

const char* kFile = "scene.geom";
const char* kGoodQuad = "q -1 0 -1  -1 0 1  1 0 1  1 0 -1  d 0.5";

// Comments, a blank line and one good primitive before the line under test, so
// the reported line number (5) cannot be right by accident (1 or the count of
// primitives would be 1 or 2).
std::string withPreamble(const std::string& bad) {
    return std::string("# header comment\n\n// another comment\n") + kGoodQuad + "\n" + bad + "\n" + kGoodQuad + "\n";
}
constexpr int kBadLine = 5;

// Runs the parser on `text`; returns the ParseError message, or fails the test
// if nothing (or something else) was thrown.
std::string parseErrorOf(const std::string& text) {
    try {
        parseSceneText(text, kFile);
    } catch (const ParseError& e) {
        return e.what();
    } catch (const std::exception& e) {
        ADD_FAILURE() << "threw a non-ParseError: " << e.what();
        return {};
    }
    ADD_FAILURE() << "no ParseError for:\n" << text;
    return {};
}

void expectError(const std::string& text, int line, const std::string& keyword) {
    const std::string msg = parseErrorOf(text);
    const std::string prefix = std::string(kFile) + ":" + std::to_string(line) + ": ";
    EXPECT_EQ(msg.rfind(prefix, 0), 0u) << "message '" << msg << "' does not start with '" << prefix << "'";
    EXPECT_NE(msg.find(keyword), std::string::npos) << "message '" << msg << "' lacks '" << keyword << "'";
}

void expectBadLine(const std::string& bad, const std::string& keyword) {
    SCOPED_TRACE("line under test: " + bad);
    expectError(withPreamble(bad), kBadLine, keyword);
}

// A temporary folder removed at the end of the test.
struct TempDir {
    fs::path dir;
    TempDir() {
        dir = fs::temp_directory_path() /
              ("tb_parser_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
               ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir);
        fs::create_directories(dir);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(dir, ec);
    }
    fs::path write(const std::string& name, const std::string& bytes) const {
        const fs::path p = dir / name;
        std::ofstream(p, std::ios::binary) << bytes;
        return p;
    }
};

}  // namespace

// ---------------------------------------------------------------- error classes

TEST(ParserErrors, UnknownPrimitiveLetter) {
    expectBadLine("x 0 0 0 1 d 0.5", "unknown primitive");
    expectBadLine("Q -1 0 -1  -1 0 1  1 0 1  1 0 -1  d 0.5", "unknown primitive");  // case-sensitive
    expectBadLine("0 0 0 1 d 0.5", "unknown primitive");
}

TEST(ParserErrors, UnknownMaterialLetter) {
    expectBadLine("q -1 0 -1  -1 0 1  1 0 1  1 0 -1  x 0.5", "unknown material");
    expectBadLine("s 0 0 0 1  m 0.5", "unknown material");
    expectBadLine("s 0 0 0 1  D 0.5", "unknown material");
}

TEST(ParserErrors, MissingMaterial) {
    expectBadLine("q -1 0 -1  -1 0 1  1 0 1  1 0 -1", "missing material");
    expectBadLine("s 0 0 0 1", "missing material");
}

TEST(ParserErrors, TooFewNumbers) {
    expectBadLine("q -1 0 -1  -1 0 1  1 0 1  1 0  d 0.5", "needs 12 numbers, got 11");
    expectBadLine("s 0 0 1  d 0.5", "needs 4 numbers, got 3");
    expectBadLine("q d 0.5", "needs 12 numbers, got 0");
    // ... and after the material letter
    expectBadLine("s 0 0 0 1  d", "needs 1 number, got 0");
    expectBadLine("s 0 0 0 1  l 0.5", "needs 2 numbers, got 1");
    expectBadLine("s 0 0 0 1  t", "needs 1 number, got 0");
}

TEST(ParserErrors, TooManyNumbers) {
    // Before the material: 13 coordinates, 5 sphere numbers.
    expectBadLine("q -1 0 -1  -1 0 1  1 0 1  1 0 -1 7  d 0.5", "needs 12 numbers, got 13");
    expectBadLine("s 0 0 0 1 2  d 0.5", "needs 4 numbers, got 5");
    // After the material.
    expectBadLine("s 0 0 0 1  d 0.5 0.5", "needs 1 number, got 2");
    expectBadLine("s 0 0 0 1  s 0.5 1", "needs 1 number, got 2");
    expectBadLine("s 0 0 0 1  t 1.5 1", "needs 1 number, got 2");
    expectBadLine("q -1 0 -1  -1 0 1  1 0 1  1 0 -1  l 0.5 1 2", "needs 2 numbers, got 3");
    // A second material after the first one.
    expectBadLine("s 0 0 0 1  d 0.5 d 0.5", "unexpected 'd' after the material");
}

TEST(ParserErrors, NotANumber) {
    expectBadLine("q -1 0 -1  -1 0 1.0x  1 0 1  1 0 -1  d 0.5", "'1.0x' is not a number");
    expectBadLine("s 0 0 0 1  d 0.5x", "'0.5x' is not a number");
    expectBadLine("s 0 0 0 1.2.3  d 0.5", "not a number");
    expectBadLine("s 0 0 0 --1  d 0.5", "not a number");
    expectBadLine("s 0 0 0 +  d 0.5", "not a number");
    expectBadLine("s 0 0 0 1e  d 0.5", "not a number");
    expectBadLine("s 0 0 0 0x10  d 0.5", "not a number");
    // A word where a coordinate belongs stops the numbers: the count is short.
    expectBadLine("q -1 0 -1  -1 0 abc  1 0 1  1 0 -1  d 0.5", "needs 12 numbers, got 5 before 'abc'");
    // ... and a word after the material's numbers is rejected as such.
    expectBadLine("s 0 0 0 1  d 0.5 abc", "unexpected 'abc' after the material");
}

TEST(ParserErrors, NaN) {
    expectBadLine("s 0 0 0 nan  d 0.5", "not a finite number");
    expectBadLine("s 0 0 0 -nan  d 0.5", "not a finite number");
    expectBadLine("s 0 0 0 +nan  d 0.5", "not a finite number");
    expectBadLine("s 0 0 0 1  d -nan", "not a finite number");
    expectBadLine("s 0 0 0 1  d nan", "not a finite number");
    expectBadLine("s 0 0 0 NaN  d 0.5", "not a finite number");
}

TEST(ParserErrors, Inf) {
    expectBadLine("s 0 0 0 inf  d 0.5", "not a finite number");
    expectBadLine("s 0 0 0 Infinity  d 0.5", "not a finite number");
    expectBadLine("s 0 0 0 -inf  d 0.5", "not a finite number");
    expectBadLine("s 0 0 0 +inf  d 0.5", "not a finite number");
    expectBadLine("s 0 0 0 +infinity  d 0.5", "not a finite number");
    expectBadLine("q -1 0 -1  -1 0 1  1 0 1  1 0 -inf  d 0.5", "not a finite number");
}

TEST(ParserErrors, FloatOverflow) {
    expectBadLine("s 0 0 0 1e39  d 0.5", "overflows a float");
    expectBadLine("s 0 -1e39 0 1  d 0.5", "overflows a float");
    expectBadLine("s 0 0 0 1  l 0.5 3.5e38", "overflows a float");
    expectBadLine("s 0 0 0 1e400  d 0.5", "out of range");  // overflows even a double
}

TEST(ParserErrors, ReflectanceOutOfRange) {
    for (const char* m : {"d -0.1", "d 1.1", "s -0.01", "s 1.5", "l -0.5 1", "l 1.0001 1"})
        expectBadLine(std::string("s 0 0 0 1  ") + m, "reflectance must be in [0, 1]");
}

TEST(ParserErrors, NegativeRadiance) {
    expectBadLine("s 0 0 0 1  l 0.5 -1", "emitted radiance must be >= 0");
    expectBadLine("q -1 0 -1  -1 0 1  1 0 1  1 0 -1  l 0.5 -0.001", "emitted radiance must be >= 0");
}

TEST(ParserErrors, NonPositiveRadius) {
    expectBadLine("s 0 0 0 0  d 0.5", "radius must be > 0");
    expectBadLine("s 0 0 0 -1  d 0.5", "radius must be > 0");
    expectBadLine("s 0 0 0 -0  d 0.5", "radius must be > 0");
}

TEST(ParserErrors, NonPositiveRefractiveIndex) {
    expectBadLine("s 0 0 0 1  t 0", "refractive index must be > 0");
    expectBadLine("s 0 0 0 1  t -1.5", "refractive index must be > 0");
}

TEST(ParserErrors, DegenerateQuad) {
    expectBadLine("q 0 0 0  1 0 0  2 0 0  3 0 0  d 0.5", "degenerate quad");       // collinear
    expectBadLine("q 1 2 3  1 2 3  1 2 3  1 2 3  d 0.5", "degenerate quad");       // one point
    expectBadLine("q 0 0 0  0 0 0  1 1 1  1 1 1  d 0.5", "degenerate quad");       // repeated pairs
    expectBadLine("q 0 0 0  1 1 0  1 0 0  0 1 0  d 0.5", "degenerate quad");       // bow tie: zero net area
    expectBadLine("q 0 0 0  0 0 0  1 0 0  0 1 0  d 0.5", "vertices 1 and 2 coincide");  // a triangle
}

TEST(ParserErrors, NonPlanarQuad) {
    // Unit square, one vertex lifted by 0.01 m: each vertex is 0.0025 m from the
    // Newell plane, against a tolerance of 1e-4 x sqrt(2) = 1.4e-4 m.
    expectBadLine("q 0 0 0  1 0 0  1 1 0.01  0 1 0  d 0.5", "non-planar quad");
    // Lifting one corner by h puts every vertex h/4 from the plane, so the
    // threshold is h = 4e-4 x sqrt(2) = 5.66e-4 m: 6.5e-4 is rejected ...
    expectBadLine("q 0 0 0  1 0 0  1 1 0.00065  0 1 0  d 0.5", "non-planar quad");
    // ... and the tolerance is relative: 1e-4 m on a 1 cm quad is rejected.
    expectBadLine("q 0 0 0  0.01 0 0  0.01 0.01 0.0001  0 0.01 0  d 0.5", "non-planar quad");
}

TEST(ParserAccepts, NearlyPlanarQuadWithinTolerance) {
    // 1e-6 m and 5e-4 m lifts on a 1 m quad (below the 5.66e-4 m threshold), and
    // 1e-4 m on a 100 m quad: all inside 1e-4 x diagonal (kPlanarityTolerance).
    EXPECT_EQ(kPlanarityTolerance, 1e-4f);
    for (const char* q : {"q 0 0 0  1 0 0  1 1 0.000001  0 1 0  d 0.5", "q 0 0 0  1 0 0  1 1 0.0005  0 1 0  d 0.5",
                          "q 0 0 0  100 0 0  100 100 0.0001  0 100 0  d 0.5"}) {
        SCOPED_TRACE(q);
        EXPECT_NO_THROW({
            const SceneDesc d = parseSceneText(q, kFile);
            EXPECT_EQ(d.quads.size(), 1u);
        });
    }
}

TEST(ParserErrors, NonConvexQuad) {
    // Dart: the third vertex (0.5, 0.5) is reflex.
    expectBadLine("q 0 0 0  2 0 0  0.5 0.5 0  0 2 0  d 0.5", "non-convex quad");
    // The same, reflex vertex first.
    expectBadLine("q 0.5 0.5 0  0 2 0  0 0 0  2 0 0  d 0.5", "non-convex quad");
}

TEST(ParserErrors, NoPrimitives) {
    expectError("# only a comment\n\n// and another\n", 3, "no primitives");
    expectError("# a comment\n   \n\t\n", 3, "no primitives");
    expectError("", 0, "no primitives");
}

TEST(ParserErrors, BinaryContent) {
    std::string nul = withPreamble("s 0 0 0 1 d 0.5");
    nul.insert(nul.find("s 0 0 0 1"), 1, '\0');
    expectError(nul, kBadLine, "binary");
    for (char c : {'\x01', '\x1b', '\x7f', '\x08'}) {
        SCOPED_TRACE(int(c));
        expectBadLine(std::string("s 0 0 0 1 d 0.5") + c, "binary");
    }
    // Even inside a comment.
    expectBadLine(std::string("# comment \x02"), "binary");
    // A PNG's signature: reported as binary (line 2, byte 0x1a), not as a syntax error.
    expectError(std::string("\x89PNG\r\n\x1a\n", 8) + "rest", 2, "binary");
}

// The 'v' syntax itself is tested in medium_test.cpp.
TEST(ParserErrors, VolumeLineMalformed) {
    expectBadLine("v volume/cloud.64 0 0 0 1 1 1", "volume 'v' needs 6 numbers, got 0 before 'volume/cloud.64'");
    expectBadLine("v", "volume");
}

TEST(ParserErrors, UnreadableFile) {
    TempDir tmp;
    const std::string missing = (tmp.dir / "does_not_exist.geom").string();
    try {
        parseSceneFile(missing);
        ADD_FAILURE() << "no ParseError for a missing file";
    } catch (const ParseError& e) {
        const std::string msg = e.what();
        EXPECT_EQ(msg.rfind(missing + ":0: ", 0), 0u) << msg;
        EXPECT_NE(msg.find("cannot open"), std::string::npos) << msg;
    }
    const std::string dir = tmp.dir.string();
    try {
        parseSceneFile(dir);
        ADD_FAILURE() << "no ParseError for a directory";
    } catch (const ParseError& e) {
        const std::string msg = e.what();
        EXPECT_EQ(msg.rfind(dir + ":0: ", 0), 0u) << msg;
        EXPECT_NE(msg.find("directory"), std::string::npos) << msg;
    }
}

TEST(ParserErrors, FileErrorsCarryThePath) {
    // Errors inside a file are reported with the path given and the line.
    TempDir tmp;
    const fs::path p = tmp.write("bad.geom", withPreamble("s 0 0 0 -1 d 0.5"));
    try {
        parseSceneFile(p.string());
        ADD_FAILURE() << "no ParseError";
    } catch (const ParseError& e) {
        EXPECT_EQ(std::string(e.what()).rfind(p.string() + ":5: sphere radius", 0), 0u) << e.what();
    }
    // A binary file: the project's own cloud volume (its header starts 64 0 0 0).
    const std::string cloud = std::string(TESTBED_SOURCE_DIR) + "/scenes/volume/cloud.64";
    try {
        parseSceneFile(cloud);
        ADD_FAILURE() << "no ParseError";
    } catch (const ParseError& e) {
        EXPECT_EQ(std::string(e.what()).rfind(cloud + ":1: binary", 0), 0u) << e.what();
    }
}

// ---------------------------------------------------------------- accepted input

TEST(ParserAccepts, ValuesAreThoseOfTheText) {
    const std::string good =
        "# header\n"                                                          // 1
        "\n"                                                                  // 2
        "q 0 0 0  2 0 0  2 1 1  0 1 1  d 0.25   # trailing comment\n"         // 3
        "s 1.5 -2 3.25 0.75  t 1.33\n"                                        // 4
        "   // indented comment\n"                                            // 5
        "q -1 3 -1  1 3 -1  1 3 1  -1 3 1  l 0.7 18 // trailing\n"           // 6
        "s 0 1 0 1  s 0.9\n"                                                  // 7
        "q 0 0 5  0 2 5  -3 2 5  -3 0 5  s 1\n"                               // 8
        "s 0 0 0 2  l 0 5\n";                                                 // 9
    const SceneDesc d = parseSceneText(good, kFile);
    EXPECT_EQ(d.path, kFile);
    ASSERT_EQ(d.quads.size(), 3u);
    ASSERT_EQ(d.spheres.size(), 3u);

    const QuadDesc& q0 = d.quads[0];
    const float want0[4][3] = {{0, 0, 0}, {2, 0, 0}, {2, 1, 1}, {0, 1, 1}};
    for (int i = 0; i < 4; ++i)
        for (int k = 0; k < 3; ++k) EXPECT_EQ(q0.v[i][k], want0[i][k]) << i << "," << k;
    EXPECT_EQ(q0.material.type, MaterialType::Diffuse);
    EXPECT_EQ(q0.material.R, 0.25f);
    EXPECT_EQ(q0.material.Le, 0.0f);
    EXPECT_EQ(q0.line, 3);

    const SphereDesc& s0 = d.spheres[0];
    EXPECT_EQ(s0.center.x, 1.5f);
    EXPECT_EQ(s0.center.y, -2.0f);
    EXPECT_EQ(s0.center.z, 3.25f);
    EXPECT_EQ(s0.radius, 0.75f);
    EXPECT_EQ(s0.material.type, MaterialType::Dielectric);
    EXPECT_EQ(s0.material.eta, 1.33f);
    EXPECT_TRUE(s0.material.isDelta());
    EXPECT_EQ(s0.line, 4);

    const QuadDesc& q1 = d.quads[1];
    EXPECT_EQ(q1.v[0].x, -1.0f);
    EXPECT_EQ(q1.v[2].y, 3.0f);
    EXPECT_EQ(q1.material.type, MaterialType::Luminaire);
    EXPECT_EQ(q1.material.R, 0.7f);
    EXPECT_EQ(q1.material.Le, 18.0f);
    EXPECT_TRUE(q1.material.isEmissive());
    EXPECT_EQ(q1.line, 6);

    EXPECT_EQ(d.spheres[1].material.type, MaterialType::Mirror);
    EXPECT_EQ(d.spheres[1].material.R, 0.9f);
    EXPECT_TRUE(d.spheres[1].material.isDelta());
    EXPECT_EQ(d.spheres[1].line, 7);

    EXPECT_EQ(d.quads[2].material.type, MaterialType::Mirror);
    EXPECT_EQ(d.quads[2].material.R, 1.0f);
    EXPECT_EQ(d.quads[2].line, 8);

    // `l 0 5`: a luminaire with R = 0 (pure emitter) is valid.
    EXPECT_EQ(d.spheres[2].material.type, MaterialType::Luminaire);
    EXPECT_EQ(d.spheres[2].material.R, 0.0f);
    EXPECT_EQ(d.spheres[2].material.Le, 5.0f);
    EXPECT_EQ(d.spheres[2].line, 9);

    EXPECT_EQ(d.luminaireCount(), 2);
}

TEST(ParserAccepts, WhitespaceCommentsAndLineEndings) {
    // Tabs, CRLF, blank lines with only whitespace, '#' and '//' comments, and
    // comment markers glued to the last number.
    const std::string text =
        "# comment\r\n"
        "\t\r\n"
        "//comment\r\n"
        "q\t-1 0 -1\t-1 0 1  1 0 1  1 0 -1\td\t0.5\r\n"
        "s 0 1 0 1 t 1.5#glued comment\r\n"
        "s 0 1 0 2 d 0.5// glued comment\r\n"
        "\r\n";
    const SceneDesc d = parseSceneText(text, kFile);
    ASSERT_EQ(d.quads.size(), 1u);
    ASSERT_EQ(d.spheres.size(), 2u);
    EXPECT_EQ(d.quads[0].v[3].z, -1.0f);
    EXPECT_EQ(d.quads[0].material.R, 0.5f);
    EXPECT_EQ(d.quads[0].line, 4);
    EXPECT_EQ(d.spheres[0].material.eta, 1.5f);
    EXPECT_EQ(d.spheres[0].line, 5);
    EXPECT_EQ(d.spheres[1].radius, 2.0f);
    EXPECT_EQ(d.spheres[1].line, 6);
    // No final newline is fine too.
    EXPECT_EQ(parseSceneText("s 0 0 0 1 d 0.5", kFile).spheres.size(), 1u);
}

TEST(ParserAccepts, NumberForms) {
    // Leading '+', exponents (either case), leading/trailing '.', '-0'.
    const SceneDesc d = parseSceneText("s +1.5 -2.5e-1 1E2 .5  l +5e-1 +1.8e+01\n"
                                       "s -.25 5. -0 2.5E-1  t +1.5\n",
                                       kFile);
    ASSERT_EQ(d.spheres.size(), 2u);
    EXPECT_EQ(d.spheres[0].center.x, 1.5f);
    EXPECT_EQ(d.spheres[0].center.y, -0.25f);
    EXPECT_EQ(d.spheres[0].center.z, 100.0f);
    EXPECT_EQ(d.spheres[0].radius, 0.5f);
    EXPECT_EQ(d.spheres[0].material.R, 0.5f);
    EXPECT_EQ(d.spheres[0].material.Le, 18.0f);
    EXPECT_EQ(d.spheres[1].center.x, -0.25f);
    EXPECT_EQ(d.spheres[1].center.y, 5.0f);
    EXPECT_EQ(d.spheres[1].center.z, 0.0f);
    EXPECT_EQ(d.spheres[1].radius, 0.25f);
    EXPECT_EQ(d.spheres[1].material.eta, 1.5f);
    // Decimal text rounds to the nearest float.
    EXPECT_EQ(parseSceneText("s 0 0 0 0.1 d 0.7", kFile).spheres[0].radius, 0.1f);
    EXPECT_EQ(parseSceneText("s 0 0 0 0.1 d 0.7", kFile).spheres[0].material.R, 0.7f);
}

TEST(ParserAccepts, ReflectanceBoundsAndZeroRadiance) {
    const SceneDesc d = parseSceneText("s 0 0 0 1 d 0\ns 0 0 0 1 d 1\ns 0 0 0 1 s 0\ns 0 0 0 1 l 1 0\n", kFile);
    ASSERT_EQ(d.spheres.size(), 4u);
    EXPECT_EQ(d.spheres[1].material.R, 1.0f);
    // `l 1 0` is a luminaire by material, but emits nothing.
    EXPECT_EQ(d.luminaireCount(), 1);
    EXPECT_FALSE(d.spheres[3].material.isEmissive());
}

TEST(ParserAccepts, SceneWithoutLuminaires) {
    const SceneDesc d = parseSceneText(withPreamble("s 0 1 0 1 t 1.5"), kFile);
    EXPECT_EQ(d.quads.size(), 2u);
    EXPECT_EQ(d.spheres.size(), 1u);
    EXPECT_EQ(d.luminaireCount(), 0);
}

TEST(ParserAccepts, ConvexNonRectangularQuad) {
    // A trapezoid and a kite-free convex quad, in both windings.
    for (const char* q : {"q 0 0 0  4 0 0  3 2 0  1 2 0  d 0.5", "q 1 2 0  3 2 0  4 0 0  0 0 0  d 0.5",
                          "q 0 0 0  1 0 0  0.8 0.6 0  0.1 0.9 0  d 0.5"}) {
        SCOPED_TRACE(q);
        EXPECT_NO_THROW(parseSceneText(q, kFile));
    }
}

TEST(ParserFile, ReadsFileWithItsPath) {
    TempDir tmp;
    const fs::path p = tmp.write("ok.geom", "# x\r\ns 0 0 0 1 d 0.5\r\n");
    const SceneDesc d = parseSceneFile(p.string());
    EXPECT_EQ(d.path, p.string());
    ASSERT_EQ(d.spheres.size(), 1u);
    EXPECT_EQ(d.spheres[0].line, 2);
}

// ---------------------------------------------------------------- resolveScenePath

TEST(ResolveScenePath, FindsProjectScenesFromAnotherDirectory) {
    TempDir tmp;
    const fs::path old = fs::current_path();
    fs::current_path(tmp.dir);  // scene4.geom does not exist here
    std::string resolved;
    try {
        resolved = resolveScenePath("scene4.geom");
    } catch (...) {
        fs::current_path(old);
        throw;
    }
    fs::current_path(old);
    EXPECT_TRUE(fs::equivalent(resolved, fs::path(TESTBED_SOURCE_DIR) / "scenes" / "scene4.geom")) << resolved;
    EXPECT_EQ(parseSceneFile(resolved).quads.size(), 7u);
}

TEST(ResolveScenePath, PrefersAnExistingPathAsGiven) {
    TempDir tmp;
    const fs::path p = tmp.write("scene4.geom", "s 0 0 0 1 d 0.5\n");
    EXPECT_EQ(resolveScenePath(p.string()), p.string());
    const fs::path old = fs::current_path();
    fs::current_path(tmp.dir);
    const std::string r = resolveScenePath("scene4.geom");
    fs::current_path(old);
    EXPECT_EQ(r, "scene4.geom");  // the local file shadows the project's
}

TEST(ResolveScenePath, MissingNameThrows) {
    try {
        resolveScenePath("no_such_scene_42.geom");
        ADD_FAILURE() << "no ParseError";
    } catch (const ParseError& e) {
        EXPECT_EQ(std::string(e.what()).rfind("no_such_scene_42.geom:0: ", 0), 0u) << e.what();
    }
}
