// Atomic file replacement: write a temporary file in the target's folder, then rename it over.
#include "image/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/error.h"

namespace rt {

namespace {

/// The process umask, read from /proc/self/status ("Umask:\t0022", Linux >= 4.7): umask(2) can
/// only be read by setting it, which would race with other threads creating files.
mode_t current_umask() {
    std::ifstream status("/proc/self/status");
    std::string line;
    while (std::getline(status, line)) {
        if (line.rfind("Umask:", 0) != 0) continue;
        try {
            return static_cast<mode_t>(std::stoul(line.substr(6), nullptr, 8) & 0777);
        } catch (const std::exception&) {
            break;
        }
    }
    return 022;
}

/// Writes all of `bytes` to `fd`; false with errno set on failure.
bool write_all(int fd, const std::vector<std::uint8_t>& bytes) {
    const std::uint8_t* p = bytes.data();
    std::size_t left = bytes.size();
    while (left > 0) {
        const ssize_t n = ::write(fd, p, std::min<std::size_t>(left, std::size_t{1} << 30));
        if (n < 0) {
            if (errno == EINTR) continue;
            return false;
        }
        p += n;
        left -= static_cast<std::size_t>(n);
    }
    return true;
}

}  // namespace

std::string folder_of(const std::string& path) {
    const std::filesystem::path folder = std::filesystem::path(path).parent_path();
    return folder.empty() ? std::string(".") : folder.string();
}

void write_file_atomically(const std::string& path, const std::vector<std::uint8_t>& bytes) {
    const auto failure = [&path](int err) { return Error(path + ": cannot write: " + std::strerror(err), 1); };

    const std::filesystem::path target(path);
    // Keep the temporary name within NAME_MAX (255) even for a long target name.
    const std::string name = target.filename().string().substr(0, 200);
    if (name.empty()) throw failure(EISDIR);
    std::string temp = (target.parent_path() / ("." + name + ".XXXXXX")).string();

    const int fd = ::mkostemp(temp.data(), O_CLOEXEC);
    if (fd < 0) throw failure(errno);
    // From here on every failure removes the temporary file; `path` is only touched by rename.
    const auto abandon = [&](int err) {
        ::close(fd);
        ::unlink(temp.c_str());
        return failure(err);
    };

    // mkstemp creates mode 0600; give the file the mode a plain open(2) would, or keep the old one.
    struct stat existing {};
    const mode_t mode = ::stat(path.c_str(), &existing) == 0 && S_ISREG(existing.st_mode)
                            ? (existing.st_mode & 0777)
                            : (0666 & ~current_umask());
    if (::fchmod(fd, mode) != 0) throw abandon(errno);
    if (!write_all(fd, bytes)) throw abandon(errno);
    if (::fsync(fd) != 0) throw abandon(errno);
    if (::close(fd) != 0) {
        const int err = errno;
        ::unlink(temp.c_str());
        throw failure(err);
    }
    if (std::rename(temp.c_str(), path.c_str()) != 0) {
        const int err = errno;
        ::unlink(temp.c_str());
        throw failure(err);
    }
}

}  // namespace rt
