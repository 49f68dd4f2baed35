#include "core/input/input_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace tb {

std::string formatBytes(uint64_t bytes) {
    char buf[64];
    if (bytes < 1024) std::snprintf(buf, sizeof buf, "%llu bytes", (unsigned long long)bytes);
    else if (bytes < (uint64_t(1) << 20)) std::snprintf(buf, sizeof buf, "%.1f KiB", double(bytes) / 1024);
    else if (bytes < (uint64_t(1) << 30)) std::snprintf(buf, sizeof buf, "%.1f MiB", double(bytes) / (1 << 20));
    else std::snprintf(buf, sizeof buf, "%.1f GiB", double(bytes) / (uint64_t(1) << 30));
    return buf;
}

namespace {

const char* fileType(mode_t m) {
    if (S_ISDIR(m)) return "a directory";
    if (S_ISFIFO(m)) return "a FIFO (named pipe)";
    if (S_ISCHR(m)) return "a character device";
    if (S_ISBLK(m)) return "a block device";
    if (S_ISSOCK(m)) return "a socket";
    return "not a regular file";
}

// Closes the descriptor on every path out.
struct Fd {
    int fd;
    ~Fd() {
        if (fd >= 0) ::close(fd);
    }
};

}  // namespace

std::string readInputFile(const std::string& path, const std::string& kind, uint64_t maxBytes) {
    // O_NONBLOCK: opening a FIFO with no writer would otherwise wait forever.
    Fd f{::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC)};
    if (f.fd < 0) throw InputFileError(path, "cannot open for reading (" + std::string(std::strerror(errno)) + ")");
    struct stat st {};
    if (::fstat(f.fd, &st) != 0) throw InputFileError(path, "cannot stat (" + std::string(std::strerror(errno)) + ")");
    if (!S_ISREG(st.st_mode))
        throw InputFileError(path, std::string("is ") + fileType(st.st_mode) + ", expected a regular " + kind);
    const std::string limit = "the limit is " + formatBytes(maxBytes) + "; raise it with --max-input-mb";
    if (uint64_t(st.st_size) > maxBytes)
        throw InputFileError(path, "is " + formatBytes(uint64_t(st.st_size)) + ", larger than " + kind + "s may be (" + limit + ")");
    std::string data;
    data.reserve(size_t(st.st_size));
    char buf[1 << 16];
    for (;;) {
        const ssize_t n = ::read(f.fd, buf, sizeof buf);
        if (n < 0) {
            if (errno == EINTR) continue;
            throw InputFileError(path, "read error (" + std::string(std::strerror(errno)) + ")");
        }
        if (n == 0) break;
        if (data.size() + size_t(n) > maxBytes)  // grew while being read (or /proc-like)
            throw InputFileError(path, "grew beyond " + formatBytes(maxBytes) + " while being read (" + limit + ")");
        data.append(buf, size_t(n));
    }
    return data;
}

}  // namespace tb
