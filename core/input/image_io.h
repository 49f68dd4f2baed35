// Image files: linear EXR (one "Y" channel, metadata in string attributes),
// PNG previews (white point and gamma), and an EXR reader for references.
// Every writer goes to a temporary file renamed into place when complete.
#pragma once

#include <cstdint>
#include <map>
#include <utility>
#include <string>
#include <vector>

#include "core/input/input_file.h"

namespace tb {

using Metadata = std::map<std::string, std::string>;

struct Image {
    int width = 0, height = 0;
    std::vector<float> pixels;
    Metadata metadata;
};

void writeExr(const std::string& path, const Image& img);
// With further float channels after "Y" (e.g. "variance.Y"), each width x height.
void writeExr(const std::string& path, const Image& img,
              const std::vector<std::pair<std::string, const std::vector<float>*>>& extraChannels);
// Limits checked on the EXR header, before any pixel is allocated.
struct ExrReadLimits {
    uint64_t maxFileBytes = kDefaultMaxInputBytes;
    uint64_t maxPixels = uint64_t(1) << 28;  // 1 GiB of floats
    int width = 0, height = 0;               // required size; 0 = any
    std::string channel;                     // a named float channel (e.g. "variance.Y"); empty = Y, else R
};
// A regular file of bounded size (core/input/input_file.h), decoded from memory.
Image readExr(const std::string& path, const ExrReadLimits& limits = {});
// `bytes` is a whole EXR file; `name` is used in messages. Throws
// std::runtime_error "name: cannot read EXR: why".
Image decodeExr(const std::string& bytes, const std::string& name, const ExrReadLimits& limits = {});
// One named float channel (e.g. "variance.Y"); an error if the file lacks it.
Image readExrChannel(const std::string& path, const std::string& channel);
// 8-bit grey PNG: v = clamp((x / white)^(1/gamma)) * 255, rounded.
void writePng(const std::string& path, const Image& img, float white = 1.0f, float gamma = 1.0f);
// Text file written atomically (JSON sidecars, CSV).
void writeTextFile(const std::string& path, const std::string& text);

// A temporary name beside `path` and the rename that publishes it.
std::string temporaryPathFor(const std::string& path);
void publish(const std::string& tmp, const std::string& path);

}  // namespace tb
