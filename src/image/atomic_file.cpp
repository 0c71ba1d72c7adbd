// Safe outputs: each file staged in an exclusive temp file beside it, all renamed together (docs/security.md, Outputs).
#include "image/atomic_file.h"

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <utility>

#include "core/error.h"
#include "image/temp_cleanup.h"

namespace rt {

namespace {

Error cannot_write(const std::string& path, int err, int exit_code = 1) {
    return Error(path + ": cannot write: " + std::strerror(err), exit_code);
}

/// The error for a destination that exists and is not a regular file (lstat's `mode`).
Error not_regular(const std::string& path, mode_t mode, int exit_code) {
    if (S_ISDIR(mode)) return cannot_write(path, EISDIR, exit_code);
    if (S_ISLNK(mode))
        return Error(path + ": cannot write: it is a symbolic link; name its target (outputs never follow or replace links)",
                     exit_code);
    const char* kind = S_ISCHR(mode) || S_ISBLK(mode) ? "a device"
                       : S_ISFIFO(mode)               ? "a FIFO"
                       : S_ISSOCK(mode)               ? "a socket"
                                                      : "something else";
    return Error(path + ": cannot write: it is " + kind + ", not a regular file", exit_code);
}

// ---- Temporary names.

/// 12 characters from [0-9A-Za-z] (71 bits) from getrandom(2), or from the clock, the pid and a
/// counter when the kernel has none to give.
std::string random_suffix() {
    static constexpr char alphabet[] = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz";
    std::array<unsigned char, 12> raw{};
    if (::getrandom(raw.data(), raw.size(), GRND_NONBLOCK) != ssize_t(raw.size())) {
        static std::atomic<std::uint64_t> counter{0};
        std::uint64_t x = std::uint64_t(std::chrono::steady_clock::now().time_since_epoch().count()) ^
                          (std::uint64_t(::getpid()) << 40) ^ counter.fetch_add(0x9e3779b97f4a7c15u);
        for (unsigned char& c : raw) {  // splitmix64 steps
            x += 0x9e3779b97f4a7c15u;
            std::uint64_t z = x;
            z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
            z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
            c = static_cast<unsigned char>(z ^ (z >> 31));
        }
    }
    std::string out;
    for (unsigned char c : raw) out += alphabet[c % 62];
    return out;
}

/// fstatat without following a symlink; false when nothing is there (errno set otherwise).
bool lstat_at(int dir_fd, const std::string& name, struct stat& info) {
    return ::fstatat(dir_fd, name.c_str(), &info, AT_SYMLINK_NOFOLLOW) == 0;
}

}  // namespace

std::string folder_of(const std::string& path) {
    const std::filesystem::path folder = std::filesystem::path(path).parent_path();
    return folder.empty() ? std::string(".") : folder.string();
}

bool same_destination(const std::string& a, const std::string& b) {
    namespace fs = std::filesystem;
    std::error_code ea, eb;
    const fs::path ca = fs::weakly_canonical(fs::absolute(a, ea), ea);
    const fs::path cb = fs::weakly_canonical(fs::absolute(b, eb), eb);
    if (ea || eb) return fs::path(a).lexically_normal() == fs::path(b).lexically_normal();
    return ca == cb;
}

void check_destination(const std::string& path) {
    if (path.empty()) throw Error("an output path is empty", 2);
    const std::string folder = folder_of(path);
    struct stat info {};
    if (::stat(folder.c_str(), &info) != 0) throw cannot_write(path, errno);
    if (!S_ISDIR(info.st_mode)) throw cannot_write(path, ENOTDIR);
    // Creating the temporary file needs write and search permission on the folder.
    if (::access(folder.c_str(), W_OK | X_OK) != 0) throw cannot_write(path, errno);
    if (std::filesystem::path(path).filename().empty()) throw cannot_write(path, EISDIR, 2);
    if (::lstat(path.c_str(), &info) == 0) {
        if (!S_ISREG(info.st_mode)) throw not_regular(path, info.st_mode, 2);
    } else if (errno != ENOENT) {
        throw cannot_write(path, errno);
    }
}

// ---- StagedFile

StagedFile::StagedFile(std::string destination) : destination_(std::move(destination)) {
    name_ = std::filesystem::path(destination_).filename().string();
    if (name_.empty()) throw cannot_write(destination_, EISDIR);
    dir_fd_ = ::open(folder_of(destination_).c_str(), O_PATH | O_DIRECTORY | O_CLOEXEC);
    if (dir_fd_ < 0) throw cannot_write(destination_, errno);
    try {
        check_replaceable();
        // A new file gets what a plain open(2) gives: 0666 minus the umask. A replacement starts
        // at 0600 and gets the old file's bits in finish(): never readable by more users than
        // the file it replaces.
        struct stat info {};
        const mode_t mode = lstat_at(dir_fd_, name_, info) ? 0600 : 0666;
        // Keep the temporary name within NAME_MAX (255) even for a long destination name.
        std::string stem = ".";
        stem.append(name_, 0, 200).append(".");
        // Cleanup signals wait while the file exists but is not yet in the registry.
        const SignalsHeld held;
        int err = EEXIST;
        for (int attempt = 0; attempt < 100 && fd_ < 0 && err == EEXIST; ++attempt) {
            const std::string candidate = stem + random_suffix();
            fd_ = ::openat(dir_fd_, candidate.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, mode);
            if (fd_ >= 0) temp_name_ = candidate;  // only a name this call created is ever unlinked
            else err = errno;
        }
        if (fd_ < 0) throw cannot_write(destination_, err);
        slot_ = register_temp(dir_fd_, temp_name_);
        if (slot_ < 0)
            throw Error(destination_ + ": cannot write: more than " + std::to_string(max_registered_temps) +
                            " outputs staged at once",
                        1);
    } catch (...) {
        abandon();
        throw;
    }
}

StagedFile::~StagedFile() { abandon(); }

std::string StagedFile::temp_path() const {
    return temp_name_.empty() ? std::string() : (std::filesystem::path(folder_of(destination_)) / temp_name_).string();
}

void StagedFile::check_replaceable() const {
    struct stat info {};
    if (lstat_at(dir_fd_, name_, info)) {
        if (!S_ISREG(info.st_mode)) throw not_regular(destination_, info.st_mode, 1);
    } else if (errno != ENOENT) {
        throw cannot_write(destination_, errno);
    }
}

void StagedFile::write(std::span<const std::uint8_t> bytes) {
    if (fd_ < 0) throw Error(destination_ + ": cannot write: the file is already finished", 1);
    const std::uint8_t* p = bytes.data();
    std::size_t left = bytes.size();
    while (left > 0) {
        const ssize_t n = ::write(fd_, p, std::min<std::size_t>(left, std::size_t{1} << 30));
        if (n < 0) {
            if (errno == EINTR) continue;
            const int err = errno;
            abandon();
            throw cannot_write(destination_, err);
        }
        p += n;
        left -= static_cast<std::size_t>(n);
    }
}

void StagedFile::write(std::string_view text) {
    write(std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
}

void StagedFile::finish() {
    if (fd_ < 0) {
        if (temp_name_.empty()) throw Error(destination_ + ": cannot write: the output was abandoned", 1);
        return;  // already finished
    }
    const auto fail = [this](int err) {
        abandon();
        return cannot_write(destination_, err);
    };
    // A replaced file keeps its permission bits (without set-id and sticky bits).
    struct stat info {};
    if (lstat_at(dir_fd_, name_, info) && S_ISREG(info.st_mode) && ::fchmod(fd_, info.st_mode & 0777) != 0)
        throw fail(errno);
    if (::fsync(fd_) != 0) throw fail(errno);
    if (::close(std::exchange(fd_, -1)) != 0) throw fail(errno);
}

void StagedFile::commit() {
    finish();
    check_replaceable();
    if (::renameat(dir_fd_, temp_name_.c_str(), dir_fd_, name_.c_str()) != 0) {
        const int err = errno;
        abandon();
        throw cannot_write(destination_, err);
    }
    committed_ = true;
    release_temp(std::exchange(slot_, -1));
    // Best effort: make the rename itself durable. The output is already in place either way.
    const int dir = ::openat(dir_fd_, ".", O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dir >= 0) {
        (void)::fsync(dir);
        ::close(dir);
    }
    ::close(std::exchange(dir_fd_, -1));
}

void StagedFile::abandon() noexcept {
    if (fd_ >= 0) ::close(std::exchange(fd_, -1));
    if (!committed_ && !temp_name_.empty()) ::unlinkat(dir_fd_, temp_name_.c_str(), 0);
    // Unlinked first, then released: a signal in between unlinks a name that is already gone.
    release_temp(std::exchange(slot_, -1));
    temp_name_.clear();
    if (dir_fd_ >= 0) ::close(std::exchange(dir_fd_, -1));
}

// ---- OutputSet

StagedFile& OutputSet::add(const std::string& destination) {
    for (const auto& f : files_)
        if (same_destination(f->destination(), destination))
            throw Error(destination + ": named for two outputs of one run ('" + f->destination() + "' too)", 2);
    files_.push_back(std::make_unique<StagedFile>(destination));
    return *files_.back();
}

void OutputSet::stage(const std::string& destination, std::span<const std::uint8_t> bytes) {
    StagedFile& file = add(destination);
    file.write(bytes);
    file.finish();
}

void OutputSet::stage(const std::string& destination, std::string_view text) {
    StagedFile& file = add(destination);
    file.write(text);
    file.finish();
}

void OutputSet::commit() {
    try {
        for (auto& f : files_) f->finish();
        for (auto& f : files_) f->check_replaceable();
        for (auto& f : files_) f->commit();
    } catch (...) {
        abandon();
        throw;
    }
    files_.clear();
}

void OutputSet::abandon() noexcept {
    for (auto& f : files_) f->abandon();
    files_.clear();
}

void write_file_atomically(const std::string& path, std::span<const std::uint8_t> bytes) {
    OutputSet outputs;
    outputs.stage(path, bytes);
    outputs.commit();
}

}  // namespace rt
