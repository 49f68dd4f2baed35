#include "image_io.h"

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

void writeExr(const std::string& path, const Image& img) {
    const std::string tmp = temporaryPathFor(path);
    try {
        Imf::Header header(img.width, img.height);
        header.channels().insert("Y", Imf::Channel(Imf::FLOAT));
        for (const auto& [k, v] : img.metadata) header.insert("testbed:" + k, Imf::StringAttribute(v));
        Imf::OutputFile file(tmp.c_str(), header);
        Imf::FrameBuffer fb;
        fb.insert("Y", Imf::Slice(Imf::FLOAT, (char*)img.pixels.data(), sizeof(float), sizeof(float) * img.width));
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

}  // namespace

Image readExr(const std::string& path, const ExrReadLimits& limits) {
    return decodeExr(readInputFile(path, "EXR image", limits.maxFileBytes), path, limits);
}

Image decodeExr(const std::string& bytes, const std::string& path, const ExrReadLimits& limits) {
    try {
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
        const char* channel = file.header().channels().findChannel("Y") ? "Y" : "R";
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
