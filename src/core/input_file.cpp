// Reading an untrusted input file: open without blocking, insist on a regular file, read at most the limit.
#include "core/input_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "core/error.h"

namespace rt {

namespace {

std::atomic<std::uint64_t> limit{default_max_input_bytes};

/// Why a read was refused; thrown inside try_read_input_file only.
struct Refused {
    std::string reason;
};

/// "1.5 GiB"-style size for messages.
std::string describe_size(std::uint64_t bytes) {
    const char* units[] = {"bytes", "KiB", "MiB", "GiB", "TiB"};
    double v = static_cast<double>(bytes);
    int u = 0;
    while (v >= 1024.0 && u < 4) {
        v /= 1024.0;
        ++u;
    }
    char text[32];
    std::snprintf(text, sizeof text, u == 0 ? "%.0f %s" : "%.1f %s", v, units[u]);
    return text;
}

}  // namespace

std::uint64_t max_input_bytes() { return limit.load(std::memory_order_relaxed); }
void set_max_input_bytes(std::uint64_t bytes) { limit.store(bytes, std::memory_order_relaxed); }

std::string read_input_file(const std::string& path, const char* what) {
    std::string text, reason;
    if (!try_read_input_file(path, text, reason)) throw Error(path + ": cannot read " + what + ": " + reason, 2);
    return text;
}

bool try_read_input_file(const std::string& path, std::string& text, std::string& reason) try {
    const auto failure = [](const std::string& why) { return Refused{why}; };
    // O_NONBLOCK: opening a FIFO with no writer would otherwise wait forever.
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
    if (fd < 0) throw failure(std::strerror(errno));
    struct Closer {
        int fd;
        ~Closer() { ::close(fd); }
    } closer{fd};

    struct stat info {};
    if (::fstat(fd, &info) != 0) throw failure(std::strerror(errno));
    if (S_ISDIR(info.st_mode)) throw failure(std::strerror(EISDIR));
    if (!S_ISREG(info.st_mode)) throw failure("Not a regular file");
    const std::uint64_t cap = max_input_bytes();
    const auto too_large = [&] {
        return failure("larger than the input limit of " + describe_size(cap) +
                       " (raise it with --max-input-size)");
    };
    if (static_cast<std::uint64_t>(info.st_size) > cap) throw too_large();
    // Regular files never block; clear O_NONBLOCK anyway so a short read means end of file.
    ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);

    text.clear();
    text.resize(static_cast<std::size_t>(info.st_size));
    std::size_t used = 0;
    for (;;) {
        if (used == text.size()) {
            // At the size fstat gave (or grown past it): probe one byte before growing the string,
            // so a file that did not grow costs no reallocation, and one that did never passes the limit.
            char probe = 0;
            const ssize_t more = ::read(fd, &probe, 1);
            if (more == 0) break;
            if (more < 0) {
                if (errno == EINTR) continue;
                throw failure(std::strerror(errno));
            }
            if (used >= cap) throw too_large();
            text.resize(static_cast<std::size_t>(std::min<std::uint64_t>(cap, used + (std::size_t{1} << 16))));
            text[used++] = probe;
            continue;
        }
        const ssize_t n = ::read(fd, text.data() + used, text.size() - used);
        if (n == 0) break;
        if (n < 0) {
            if (errno == EINTR) continue;
            throw failure(std::strerror(errno));
        }
        used += static_cast<std::size_t>(n);
    }
    text.resize(used);
    return true;
} catch (const Refused& refused) {
    text.clear();
    reason = refused.reason;
    return false;
}

}  // namespace rt
