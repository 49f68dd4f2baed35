#include "core/input/image_io.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <png.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <stdexcept>

namespace tb {

std::string temporaryPathFor(const std::string& path) {
    return path + ".tmp" + std::to_string(::getpid());
}

void publish(const std::string& tmp, const std::string& path) {
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) {
        std::filesystem::remove(tmp, ec);
        throw std::runtime_error(path + ": cannot rename the finished file into place");
    }
}

void writeExr(const std::string& path, const Image& img) { writeExr(path, img, {}); }

void writeExr(const std::string& path, const Image& img,
              const std::vector<std::pair<std::string, const std::vector<float>*>>& extraChannels) {
    const std::string tmp = temporaryPathFor(path);
    try {
        Imf::Header header(img.width, img.height);
        header.channels().insert("Y", Imf::Channel(Imf::FLOAT));
        for (const auto& [name, px] : extraChannels) header.channels().insert(name, Imf::Channel(Imf::FLOAT));
        for (const auto& [k, v] : img.metadata) header.insert("testbed:" + k, Imf::StringAttribute(v));
        Imf::OutputFile file(tmp.c_str(), header);
        Imf::FrameBuffer fb;
        fb.insert("Y", Imf::Slice(Imf::FLOAT, (char*)img.pixels.data(), sizeof(float), sizeof(float) * img.width));
        for (const auto& [name, px] : extraChannels)
            fb.insert(name, Imf::Slice(Imf::FLOAT, (char*)px->data(), sizeof(float), sizeof(float) * img.width));
        file.setFrameBuffer(fb);
        file.writePixels(img.height);
    } catch (const std::exception& e) {
        std::error_code ec;
        std::filesystem::remove(tmp, ec);
        throw std::runtime_error(path + ": cannot write EXR: " + e.what());
    }
    publish(tmp, path);
}

namespace {

// The whole file in memory, as OpenEXR's input stream: reading past the end
// throws, as IStream::read must.
class MemoryIStream : public Imf::IStream {
public:
    MemoryIStream(const std::string& bytes, const std::string& name) : Imf::IStream(name.c_str()), bytes_(bytes) {}
    bool read(char c[], int n) override {
        if (n < 0 || uint64_t(n) > bytes_.size() - pos_) throw std::runtime_error("unexpected end of file");
        std::memcpy(c, bytes_.data() + pos_, size_t(n));
        pos_ += uint64_t(n);
        return pos_ < bytes_.size();
    }
    uint64_t tellg() override { return pos_; }
    void seekg(uint64_t pos) override {
        if (pos > bytes_.size()) throw std::runtime_error("seek past the end of file");
        pos_ = pos;
    }

private:
    const std::string& bytes_;
    uint64_t pos_ = 0;
};

// OpenEXR 3.1 trusts the sizes inside a file: a string attribute of declared
// size 2^31 - 1 in a 100-byte file makes it allocate 2 GB before it reads a
// byte (found by fuzz_exr), and a preview or string vector carries its own
// counts. So walk the header(s) first, with the whole file known, and refuse
// any attribute larger than the bytes left or with inconsistent inner counts.
// Layout (openexr.com, "OpenEXR file layout"): magic 76 2f 31 01, a 4-byte
// version with flags, then per part: attributes (name\0 type\0 int32 size,
// value) ended by a \0; a multi-part file ends its list of headers with an
// empty header (a lone \0).
// Bytes of the fixed-size attribute types of OpenEXR 3.1 (0: not fixed).
// OpenEXR reads these by their type, not by the declared size, so a
// declared size that differs would put the reader out of step.
size_t fixedAttributeSize(const std::string& t) {
    static const std::map<std::string, size_t> sizes{
        {"box2i", 16},  {"box2f", 16}, {"chromaticities", 32}, {"compression", 1}, {"deepImageState", 1},
        {"double", 8},  {"envmap", 1}, {"float", 4},           {"int", 4},         {"keycode", 28},
        {"lineOrder", 1}, {"m33d", 72}, {"m33f", 36},          {"m44d", 128},      {"m44f", 64},
        {"rational", 8}, {"tiledesc", 9}, {"timecode", 8},     {"v2d", 16},        {"v2f", 8},
        {"v2i", 8},     {"v3d", 24},   {"v3f", 12},            {"v3i", 12}};
    const auto it = sizes.find(t);
    return it == sizes.end() ? 0 : it->second;
}

void checkExrStructure(const std::string& b) {
    auto fail = [](const std::string& why) { throw std::runtime_error(why); };
    auto le32 = [&](size_t at) {
        return int32_t(uint32_t(uint8_t(b[at])) | uint32_t(uint8_t(b[at + 1])) << 8 | uint32_t(uint8_t(b[at + 2])) << 16 |
                       uint32_t(uint8_t(b[at + 3])) << 24);
    };
    if (b.size() < 8 || b.compare(0, 4, "\x76\x2f\x31\x01") != 0) fail("not an OpenEXR file (bad magic number)");
    const uint32_t flags = uint32_t(le32(4));
    const bool multipart = flags & 0x1000;
    size_t pos = 8;
    // OpenEXR reads at most 31 characters (255 with the long-names flag) and
    // then carries on, out of step with the terminator: refuse longer ones.
    const size_t maxName = flags & 0x400 ? 255 : 31;
    auto cstring = [&](const char* what) {
        const size_t end = b.find('\0', pos);
        if (end == std::string::npos) fail(std::string("header ends inside an attribute ") + what);
        if (end - pos > maxName) fail(std::string("attribute ") + what + " longer than " + std::to_string(maxName) + " characters");
        std::string s = b.substr(pos, end - pos);
        pos = end + 1;
        return s;
    };
    for (int part = 0;; ++part) {
        if (pos >= b.size()) fail("header is truncated");
        if (b[pos] == '\0') {  // end of this header (or, multi-part, of the list)
            ++pos;
            if (!multipart || part > 0) break;
            fail("empty header");
        }
        while (pos < b.size() && b[pos] != '\0') {
            const std::string name = cstring("name"), type = cstring("type");
            if (pos + 4 > b.size()) fail("header is truncated in attribute '" + name + "'");
            const int32_t size = le32(pos);
            pos += 4;
            if (size < 0 || uint64_t(size) > b.size() - pos)
                fail("attribute '" + name + "' declares " + std::to_string(size) + " bytes, more than the file holds");
            const size_t fixed = fixedAttributeSize(type);
            if (fixed && uint64_t(size) != fixed)
                fail("attribute '" + name + "' of type " + type + " has " + std::to_string(size) + " bytes, expected " +
                     std::to_string(fixed));
            if (type == "idmanifest") fail("attribute '" + name + "': ID manifests are not supported");
            if (type == "chlist") {  // entries name\0, int32 type, 4 bytes, int32 x, y sampling; then \0
                size_t at = pos;
                const size_t end = pos + size_t(size);
                int channels = 0;
                for (;;) {
                    if (at >= end) fail("channel list is not terminated within its attribute");
                    if (b[at] == '\0') break;
                    const size_t nul = b.find('\0', at);
                    if (nul >= end || nul - at > maxName) fail("channel list entry is malformed");
                    at = nul + 1;
                    if (end - at < 16) fail("channel list entry is truncated");
                    at += 16;
                    if (++channels > 64) fail("more than 64 channels");
                }
                if (at + 1 != end) fail("channel list is shorter than its attribute");
            } else if (type == "preview") {  // uint32 width, height, then 4 bytes per pixel
                if (size < 8) fail("preview attribute too short");
                const uint64_t w = uint32_t(le32(pos)), h = uint32_t(le32(pos + 4));
                if (8 + 4 * w * h != uint64_t(size)) fail("preview attribute size does not match its dimensions");
            } else if (type == "stringvector") {  // int32 length + bytes, repeated
                for (size_t at = pos, end = pos + size_t(size); at < end;) {
                    if (end - at < 4) fail("string vector attribute is truncated");
                    const int32_t n = le32(at);
                    at += 4;
                    if (n < 0 || size_t(n) > end - at) fail("string vector entry longer than its attribute");
                    at += size_t(n);
                }
            }
            pos += size_t(size);
        }
        if (!multipart) break;
        if (pos >= b.size()) fail("header is truncated");
        ++pos;  // this part's terminating \0
    }
}

}  // namespace

Image readExrChannel(const std::string& path, const std::string& channel) {
    ExrReadLimits limits;
    limits.channel = channel;
    return readExr(path, limits);
}

Image readExr(const std::string& path, const ExrReadLimits& limits) {
    return decodeExr(readInputFile(path, "EXR image", limits.maxFileBytes), path, limits);
}

Image decodeExr(const std::string& bytes, const std::string& path, const ExrReadLimits& limits) {
    try {
        checkExrStructure(bytes);
        // OpenEXR's own sanity check on the header: no window or tile beyond these.
        static std::once_flag once;
        std::call_once(once, [] {
            Imf::Header::setMaxImageSize(65536, 65536);
            Imf::Header::setMaxTileSize(4096, 4096);
        });
        MemoryIStream stream(bytes, path);
        Imf::InputFile file(stream);
        const auto dw = file.header().dataWindow();
        // In 64 bits: the corners are arbitrary ints in a hostile file.
        const int64_t w = int64_t(dw.max.x) - dw.min.x + 1, h = int64_t(dw.max.y) - dw.min.y + 1;
        if (w <= 0 || h <= 0) throw std::runtime_error("empty data window");
        if (limits.width > 0 && (w != limits.width || h != limits.height))
            throw std::runtime_error("image is " + std::to_string(w) + "x" + std::to_string(h) + ", expected " +
                                     std::to_string(limits.width) + "x" + std::to_string(limits.height));
        if (uint64_t(w) * uint64_t(h) > limits.maxPixels)
            throw std::runtime_error("image is " + std::to_string(w) + "x" + std::to_string(h) + ", more than " +
                                     std::to_string(limits.maxPixels) + " pixels");
        const std::string& wanted = limits.channel;
        const char* channel = !wanted.empty() ? wanted.c_str() : file.header().channels().findChannel("Y") ? "Y" : "R";
        if (!wanted.empty() && !file.header().channels().findChannel(channel)) throw std::runtime_error("no " + wanted + " channel");
        if (!file.header().channels().findChannel(channel)) throw std::runtime_error("no Y or R channel");
        Image img;
        img.width = int(w);
        img.height = int(h);
        img.pixels.assign(size_t(w) * size_t(h), 0.0f);
        Imf::FrameBuffer fb;
        // Slice::Make computes the base pointer for the window's origin without overflow.
        fb.insert(channel, Imf::Slice::Make(Imf::FLOAT, img.pixels.data(), dw, sizeof(float), sizeof(float) * size_t(w)));
        file.setFrameBuffer(fb);
        file.readPixels(dw.min.y, dw.max.y);
        for (auto it = file.header().begin(); it != file.header().end(); ++it) {
            const std::string name = it.name();
            if (name.rfind("testbed:", 0) == 0)
                if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&it.attribute()))
                    img.metadata[name.substr(8)] = s->value();
        }
        return img;
    } catch (const std::exception& e) {
        throw std::runtime_error(path + ": cannot read EXR: " + e.what());
    }
}

void writePng(const std::string& path, const Image& img, float white, float gamma) {
    const std::string tmp = temporaryPathFor(path);
    FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) throw std::runtime_error(path + ": cannot open for writing");
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!png || !info || setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        std::fclose(f);
        std::remove(tmp.c_str());
        throw std::runtime_error(path + ": cannot write PNG");
    }
    png_init_io(png, f);
    png_set_IHDR(png, info, img.width, img.height, 8, PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    std::vector<png_byte> row(img.width);
    const float invGamma = 1.0f / gamma;
    for (int y = 0; y < img.height; ++y) {
        for (int x = 0; x < img.width; ++x) {
            float v = img.pixels[size_t(y) * img.width + x] / white;
            v = std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.0f;
            if (gamma != 1.0f) v = std::pow(v, invGamma);
            row[x] = static_cast<png_byte>(std::lround(v * 255.0f));
        }
        png_write_row(png, row.data());
    }
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    if (std::fclose(f) != 0) {
        std::remove(tmp.c_str());
        throw std::runtime_error(path + ": write error");
    }
    publish(tmp, path);
}

void writeTextFile(const std::string& path, const std::string& text) {
    const std::string tmp = temporaryPathFor(path);
    {
        std::ofstream f(tmp, std::ios::binary);
        if (!f) throw std::runtime_error(path + ": cannot open for writing");
        f << text;
        f.flush();
        if (!f) {
            std::filesystem::remove(tmp);
            throw std::runtime_error(path + ": write error");
        }
    }
    publish(tmp, path);
}

}  // namespace tb
