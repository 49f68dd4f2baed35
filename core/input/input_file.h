// The one gate every input file goes through (scene, cloud, reference EXR,
// experiment config): it must be a regular file of bounded size. A directory,
// a FIFO, a device such as /dev/zero or a socket is refused at once, never
// read: the file is opened non-blocking and checked with fstat on the open
// descriptor (no race between the check and the read), and the read stops at
// the bound even if the file grows meanwhile.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace tb {

// 256 MiB: 100x the largest seed file (scene10.geom, 2.1 MB; cloud.128, 2.1 MB).
// The CLI's --max-input-mb changes it.
inline constexpr uint64_t kDefaultMaxInputBytes = uint64_t(256) << 20;

struct InputFileError : std::runtime_error {
    // what() = "PATH: REASON"; reason() alone, for callers that add their own
    // prefix (the parser's "PATH:0: ").
    InputFileError(const std::string& path, const std::string& reason)
        : std::runtime_error(path + ": " + reason), reason_(reason) {}
    const std::string& reason() const { return reason_; }

private:
    std::string reason_;
};

// The whole content of `path`. `kind` names what was expected in messages
// ("scene file", "cloud volume", "EXR image"). Throws InputFileError.
std::string readInputFile(const std::string& path, const std::string& kind, uint64_t maxBytes = kDefaultMaxInputBytes);

// "256 MiB", "1.5 GiB", "812 bytes": sizes in messages.
std::string formatBytes(uint64_t bytes);

}  // namespace tb
