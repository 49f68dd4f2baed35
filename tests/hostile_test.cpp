// Hostile input: the input-file gate, the cloud reader, the EXR
// reader's header checks and the memory budget. Each refusal is checked for
// its message, and each accepting path for the exact content.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <future>
#include <string>

#include "core/input/cloud.h"
#include "core/input/image_io.h"
#include "core/input/input_file.h"
#include "core/input/memory_budget.h"
#include "core/input/parser.h"
#include "core/render/params.h"
#include "experiments/experiment_config.h"
#include "experiments/job.h"

namespace fs = std::filesystem;
using namespace tb;

namespace {

struct TempDir {
    fs::path dir;
    TempDir() {
        dir = fs::temp_directory_path() / ("tb_hostile_" + std::to_string(::getpid()) + "_" +
                                           ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::create_directories(dir);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(dir, ec);
    }
    std::string write(const std::string& name, const std::string& bytes) const {
        std::ofstream(dir / name, std::ios::binary) << bytes;
        return (dir / name).string();
    }
};

// The message of the exception `f` throws (of type E), or a test failure.
template <class E, class F>
std::string errorOf(F f) {
    try {
        f();
    } catch (const E& e) {
        return e.what();
    }
    ADD_FAILURE() << "no exception";
    return {};
}

std::string cloudBytes(uint32_t nx, uint32_t ny, uint32_t nz, size_t payload) {
    std::string b(12 + payload, '\0');
    for (int i = 0; i < 4; ++i) {
        b[i] = char(nx >> (8 * i)), b[4 + i] = char(ny >> (8 * i)), b[8 + i] = char(nz >> (8 * i));
    }
    return b;
}

const std::string kSource = TESTBED_SOURCE_DIR;

}  // namespace

// ---------------------------------------------------------------- input files

TEST(InputFile, RegularFileReadWhole) {
    TempDir t;
    const std::string bytes("a\0b\nc", 5);
    EXPECT_EQ(readInputFile(t.write("f.geom", bytes), "scene file"), bytes);
    EXPECT_EQ(readInputFile(t.write("empty.geom", ""), "scene file"), "");
}

TEST(InputFile, RefusesWhatIsNotARegularFile) {
    TempDir t;
    EXPECT_NE(errorOf<InputFileError>([&] { readInputFile(t.dir.string(), "scene file"); }).find("is a directory, expected a regular scene file"),
              std::string::npos);
    EXPECT_NE(errorOf<InputFileError>([&] { readInputFile("/dev/zero", "scene file"); }).find("/dev/zero: is a character device"),
              std::string::npos);
    EXPECT_NE(errorOf<InputFileError>([&] { readInputFile((t.dir / "missing").string(), "scene file"); }).find("cannot open for reading"),
              std::string::npos);
    // A FIFO with no writer: refused at once. Run in a thread so that a
    // blocking open fails the test by timeout instead of hanging the suite.
    const std::string fifo = (t.dir / "fifo").string();
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    auto fut = std::async(std::launch::async, [&] {
        return errorOf<InputFileError>([&] { readInputFile(fifo, "cloud volume"); });
    });
    if (fut.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
        ADD_FAILURE() << "open/read of a FIFO blocked";
        const int w = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);  // release the blocked reader
        if (w >= 0) ::close(w);
    }
    EXPECT_NE(fut.get().find("is a FIFO (named pipe), expected a regular cloud volume"), std::string::npos);
}

TEST(InputFile, SizeBound) {
    TempDir t;
    const std::string p = t.write("big.geom", std::string(1001, 'x'));
    EXPECT_EQ(readInputFile(p, "scene file", 1001).size(), 1001u);  // the bound itself is allowed
    const std::string msg = errorOf<InputFileError>([&] { readInputFile(p, "scene file", 1000); });
    EXPECT_NE(msg.find("is 1001 bytes, larger than scene files may be (the limit is 1000 bytes; raise it with --max-input-mb)"),
              std::string::npos)
        << msg;
    // The parser goes through the same gate and keeps its "file:0:" form.
    const std::string pmsg = errorOf<ParseError>([&] { parseSceneFile(p, 1000); });
    EXPECT_EQ(pmsg.rfind(p + ":0: is 1001 bytes", 0), 0u) << pmsg;
    EXPECT_EQ(errorOf<ParseError>([&] { parseSceneFile("/dev/zero"); }).rfind("/dev/zero:0: is a character device", 0), 0u);
}

// ---------------------------------------------------------------- clouds

TEST(CloudReader, ProjectCloudsHeaderAndOrder) {
    for (uint32_t n : {64u, 128u}) {
        const std::string path = kSource + "/scenes/volume/cloud." + std::to_string(n);
        const Cloud c = readCloud(path);
        EXPECT_EQ(c.nx, n);
        EXPECT_EQ(c.ny, n);
        EXPECT_EQ(c.nz, n);
        ASSERT_EQ(c.density.size(), size_t(n) * n * n);
        // at() against the raw bytes at offset 12 + (z N + y) N + x.
        std::ifstream f(path, std::ios::binary);
        const std::string raw((std::istreambuf_iterator<char>(f)), {});
        for (uint32_t k = 0; k < 1000; ++k) {
            const uint32_t x = (k * 7919u) % n, y = (k * 104729u) % n, z = (k * 15485863u) % n;
            ASSERT_EQ(c.at(x, y, z), uint8_t(raw[12 + (size_t(z) * n + y) * n + x]));
        }
    }
}

TEST(CloudReader, XFastestOrder) {
    // 3 x 2 x 2 with density = index: at(x, y, z) must be x + 3 (y + 2 z).
    std::string b = cloudBytes(3, 2, 2, 12);
    for (int i = 0; i < 12; ++i) b[12 + i] = char(i);
    const Cloud c = parseCloud(b, "c.vol");
    for (uint32_t z = 0; z < 2; ++z)
        for (uint32_t y = 0; y < 2; ++y)
            for (uint32_t x = 0; x < 3; ++x) EXPECT_EQ(c.at(x, y, z), x + 3 * (y + 2 * z));
}

TEST(CloudReader, SizeRule) {
    EXPECT_EQ(parseCloud(cloudBytes(4, 4, 4, 64), "ok").density.size(), 64u);
    const std::string trunc = errorOf<CloudError>([] { parseCloud(cloudBytes(4, 4, 4, 63), "c.vol"); });
    EXPECT_EQ(trunc, "c.vol: file is 75 bytes, expected 12 + 4 x 4 x 4 bytes (it is truncated)");
    const std::string over = errorOf<CloudError>([] { parseCloud(cloudBytes(4, 4, 4, 65), "c.vol"); });
    EXPECT_EQ(over, "c.vol: file is 77 bytes, expected 12 + 4 x 4 x 4 = 76 bytes (it has trailing bytes)");
    EXPECT_NE(errorOf<CloudError>([] { parseCloud(std::string(11, '\0'), "c.vol"); }).find("too short for the 12-byte header"),
              std::string::npos);
    EXPECT_NE(errorOf<CloudError>([] { parseCloud(cloudBytes(4, 0, 4, 0), "c.vol"); }).find("expected each >= 1"), std::string::npos);
    // Dimensions whose product overflows 64 bits are refused, not wrapped.
    EXPECT_NE(errorOf<CloudError>([] { parseCloud(cloudBytes(0xffffffffu, 0xffffffffu, 0xffffffffu, 1), "c.vol"); }).find("truncated"),
              std::string::npos);
    EXPECT_NE(errorOf<CloudError>([] { parseCloud(cloudBytes(0x10000u, 0x10000u, 0x10000u, 0), "c.vol"); }).find("truncated"),
              std::string::npos);
}

TEST(CloudReader, FilesGoThroughTheGate) {
    TempDir t;
    EXPECT_NE(errorOf<CloudError>([] { readCloud("/dev/zero"); }).find("is a character device"), std::string::npos);
    const std::string p = t.write("cloud.4", cloudBytes(4, 4, 4, 64));
    EXPECT_EQ(readCloud(p).nx, 4u);
    EXPECT_NE(errorOf<CloudError>([&] { readCloud(p, 75); }).find("larger than cloud volumes may be"), std::string::npos);
    const std::string bad = t.write("cloud.bad", cloudBytes(4, 4, 4, 10));
    EXPECT_EQ(errorOf<CloudError>([&] { readCloud(bad); }).rfind(bad + ": file is 22 bytes", 0), 0u);
}

// ---------------------------------------------------------------- EXR reader

TEST(ExrReader, RoundTripAndHeaderChecks) {
    TempDir t;
    const std::string p = (t.dir / "img.exr").string();
    Image img{5, 3, {}, {{"k", "v"}}};
    for (int i = 0; i < 15; ++i) img.pixels.push_back(float(i) * 0.25f);
    writeExr(p, img);
    const Image back = readExr(p);
    EXPECT_EQ(back.width, 5);
    EXPECT_EQ(back.height, 3);
    EXPECT_EQ(back.pixels, img.pixels);
    EXPECT_EQ(back.metadata.at("k"), "v");
    // Refused from the header, before pixels are allocated.
    EXPECT_NE(errorOf<std::runtime_error>([&] { readExr(p, {kDefaultMaxInputBytes, 1u << 28, 4, 3, ""}); }).find("image is 5x3, expected 4x3"),
              std::string::npos);
    EXPECT_NE(errorOf<std::runtime_error>([&] { readExr(p, {kDefaultMaxInputBytes, 14, 0, 0, ""}); }).find("more than 14 pixels"),
              std::string::npos);
    // Truncated and garbage files are errors naming the file.
    std::ifstream f(p, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(f)), {});
    for (size_t cut : {size_t(0), size_t(3), size_t(40), bytes.size() / 2, bytes.size() - 1}) {
        SCOPED_TRACE(cut);
        const std::string msg = errorOf<std::runtime_error>([&] { decodeExr(bytes.substr(0, cut), "cut.exr"); });
        EXPECT_EQ(msg.rfind("cut.exr: cannot read EXR: ", 0), 0u) << msg;
    }
    EXPECT_NE(errorOf<std::runtime_error>([] { readExr("/dev/zero"); }).find("expected a regular EXR image"), std::string::npos);
}

// ---------------------------------------------------------------- memory

TEST(MemoryBudget, FilmBytesAndRefusal) {
    // Per pixel and layer: a double sum, the float image and the writer's float copy.
    EXPECT_EQ(filmBytes(640, 480, 1, false), 640u * 480u * 16u);
    EXPECT_EQ(filmBytes(640, 480, 3, true), 640u * 480u * (3u * 16u + 6u));
    EXPECT_EQ(filmBytes(65536, 65536, 1, false), uint64_t(65536) * 65536 * 16);  // no 32-bit overflow
    EXPECT_GT(availableMemoryBytes(), 0u);
    checkMemory({1000, 24}, 1024, "run");  // exactly at the limit: allowed
    const std::string msg = errorOf<std::runtime_error>([] { checkMemory({uint64_t(3) << 20, uint64_t(1) << 20}, uint64_t(2) << 20, "8x8 with lt"); });
    EXPECT_EQ(msg, "8x8 with lt needs about 4.0 MiB (film and images 3.0 MiB, integrator 1.0 MiB), more than the --max-memory limit of 2.0 MiB");
    // Without a limit, the machine's MemAvailable decides.
    EXPECT_NE(errorOf<std::runtime_error>([] { checkMemory({filmBytes(65536, 65536, 64, true), 0}, 0, "huge"); }).find("MemAvailable"),
              std::string::npos);
}

// ---------------------------------------------------------------- regressions

// Found while hardening: lt with --max-bounces 200 overran the light
// subpath's vertex array (the CLI now caps --max-bounces at 64; the library
// entry point refuses it too, before any sample).
TEST(Regressions, LightTracerBouncesBeyondPathArray) {
    JobSpec spec;
    spec.scene = "scene0.geom";
    spec.integrator = "lt";
    spec.width = 4, spec.height = 3;
    spec.render.spp = 1;
    spec.maxBounces = 200;  // hung (memory corruption) before the check
    EXPECT_NE(errorOf<ParamError>([&] { runJob(spec); }).find("lt supports --max-bounces up to 64"), std::string::npos);
    spec.maxBounces = 64;
    EXPECT_EQ(runJob(spec).stats.spp, 1);
}

TEST(Regressions, JobRefusesMemoryBeforeRendering) {
    JobSpec spec;
    spec.scene = "scene3.geom";
    spec.integrator = "pt";
    spec.width = 2000, spec.height = 1000;
    spec.maxMemoryBytes = uint64_t(10) << 20;
    EXPECT_NE(errorOf<std::runtime_error>([&] { runJob(spec); }).find("2000x1000 with pt needs about 30.5 MiB"), std::string::npos);
}

// Found by fuzz_exr (files in tests/fuzz/regressions/exr/): OpenEXR 3.1 trusts
// sizes inside the file. Each is now refused by the header walk before
// OpenEXR allocates, with a message naming the attribute.
TEST(Regressions, ExrSizesInsideTheFile) {
    const std::string dir = kSource + "/tests/fuzz/regressions/exr/";
    auto msgOf = [&](const std::string& bytes) {
        return errorOf<std::runtime_error>([&] { decodeExr(bytes, "x.exr"); });
    };
    auto file = [&](const std::string& name) {
        std::ifstream f(dir + name, std::ios::binary);
        return std::string((std::istreambuf_iterator<char>(f)), {});
    };
    // A 29-byte file whose string attribute declares 2^31 - 1 bytes (OpenEXR allocated 2 GB).
    EXPECT_NE(msgOf(file("string-attribute-2GB.exr")).find("attribute 'owner' declares 2147483647 bytes, more than the file holds"),
              std::string::npos);
    // A channel list one byte longer than its declared size: OpenEXR read on
    // out of step and took the next bytes as an opaque attribute of 1.6 GB.
    EXPECT_NE(msgOf(file("chlist-size-desync-opaque-1GB.exr")).find("channel list is not terminated within its attribute"),
              std::string::npos);
    const std::string head("v/1\x01\x02\0\0\0", 8);
    auto attr = [](const std::string& name, const std::string& type, const std::string& value) {
        std::string a = name + '\0' + type + '\0';
        const uint32_t n = uint32_t(value.size());
        for (int i = 0; i < 4; ++i) a += char(n >> (8 * i));
        return a + value;
    };
    // Names longer than OpenEXR reads (31 characters without the long-names flag).
    EXPECT_NE(msgOf(head + attr(std::string(32, 'n'), "int", std::string(4, '\0')) + '\0').find("longer than 31 characters"),
              std::string::npos);
    // A fixed-size type with another declared size.
    EXPECT_NE(msgOf(head + attr("dataWindow", "box2i", std::string(4, '\0')) + '\0').find("has 4 bytes, expected 16"), std::string::npos);
    // A preview claiming 65535 x 65535 pixels in 8 bytes (16 GB for OpenEXR to allocate).
    EXPECT_NE(msgOf(head + attr("preview", "preview", std::string("\xff\xff\0\0\xff\xff\0\0", 8)) + '\0').find("preview attribute size"),
              std::string::npos);
    // A string vector entry longer than its attribute.
    EXPECT_NE(msgOf(head + attr("multiView", "stringvector", std::string("\xff\xff\xff\x0f" "ab", 6)) + '\0').find("string vector entry"),
              std::string::npos);
}

// Found by fuzz_config (tests/fuzz/regressions/config/): toml++ 3.3.0 reaches
// TOML_UNREACHABLE on some non-ASCII characters (its issues #190, #295), so
// the config reader refuses non-ASCII bytes before toml++ sees them.
TEST(Regressions, ConfigNonAsciiRefusedBeforeToml) {
    std::ifstream f(kSource + "/tests/fuzz/regressions/config/toml-unicode-unreachable.toml", std::ios::binary);
    const std::string found((std::istreambuf_iterator<char>(f)), {});
    ASSERT_FALSE(found.empty());
    EXPECT_EQ(errorOf<std::runtime_error>([&] { parseExperimentConfig(found, "c.toml"); }).rfind("c.toml:5: non-ASCII byte 0xcf", 0), 0u);
    // toml++'s own reproducer (#190): U+00A7 after a line-ending backslash.
    EXPECT_NE(errorOf<std::runtime_error>([] { parseExperimentConfig("s = \"\"\"\\\n\xc2\xa7\"\"\"\n", "c.toml"); })
                  .find("c.toml:2: non-ASCII byte 0xc2; experiment configs must be ASCII"),
              std::string::npos);
}
