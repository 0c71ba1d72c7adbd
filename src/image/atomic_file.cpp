// Safe outputs: every file of a run is staged in an exclusive temporary file beside its destination, then all are renamed over (docs/security.md, Outputs).
#include "image/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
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
#include <mutex>
#include <utility>

#include "core/error.h"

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

// ---- Signal cleanup: a fixed-size registry the handler can walk without locks or allocation.

/// One temporary file the handler must remove: unlinkat(dir_fd, name). `state` is 0 (free),
/// 1 (being filled) or 2 (live); the handler only reads slots in state 2.
struct TempSlot {
    std::atomic<int> state{0};
    int dir_fd = -1;
    char name[256] = {};
};

constexpr std::size_t max_staged_files = 64;
std::array<TempSlot, max_staged_files> temp_slots;
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs lock-free atomics");

constexpr std::array<int, 6> cleanup_signals = {SIGHUP, SIGINT, SIGQUIT, SIGTERM, SIGPIPE, SIGXFSZ};

/// Async-signal-safe: unlinks every live temporary file, then dies of `sig` with its default
/// action, so the exit status still says "killed by signal".
void remove_temps_and_reraise(int sig) {
    for (TempSlot& slot : temp_slots)
        if (slot.state.load(std::memory_order_acquire) == 2) ::unlinkat(slot.dir_fd, slot.name, 0);
    ::signal(sig, SIG_DFL);
    ::raise(sig);  // blocked until this handler returns, then delivered with the default action
}

/// Installs the handler once for each cleanup signal that is not ignored: a signal the parent
/// set to SIG_IGN (nohup, a background job's SIGINT) stays ignored.
void install_cleanup_handler() {
    static std::once_flag once;
    std::call_once(once, [] {
        struct sigaction action {};
        action.sa_handler = remove_temps_and_reraise;
        sigemptyset(&action.sa_mask);
        for (int sig : cleanup_signals) sigaddset(&action.sa_mask, sig);
        for (int sig : cleanup_signals) {
            struct sigaction old {};
            if (::sigaction(sig, nullptr, &old) != 0) continue;
            if (old.sa_handler == SIG_IGN) continue;
            ::sigaction(sig, &action, nullptr);
        }
    });
}

/// Blocks the cleanup signals in this thread for its lifetime (the writing thread is the only
/// one left once a render has finished).
class SignalsHeld {
public:
    SignalsHeld() {
        sigset_t set;
        sigemptyset(&set);
        for (int sig : cleanup_signals) sigaddset(&set, sig);
        ::pthread_sigmask(SIG_BLOCK, &set, &old_);
    }
    ~SignalsHeld() { ::pthread_sigmask(SIG_SETMASK, &old_, nullptr); }
    SignalsHeld(const SignalsHeld&) = delete;
    SignalsHeld& operator=(const SignalsHeld&) = delete;

private:
    sigset_t old_;
};

/// Claims a registry slot for (dir_fd, name); -1 when all are taken.
int register_temp(int dir_fd, const std::string& name) {
    install_cleanup_handler();
    for (std::size_t i = 0; i < temp_slots.size(); ++i) {
        int expected = 0;
        if (!temp_slots[i].state.compare_exchange_strong(expected, 1, std::memory_order_acq_rel)) continue;
        temp_slots[i].dir_fd = dir_fd;
        const std::size_t n = std::min(name.size(), sizeof temp_slots[i].name - 1);
        std::memcpy(temp_slots[i].name, name.data(), n);
        temp_slots[i].name[n] = '\0';
        temp_slots[i].state.store(2, std::memory_order_release);
        return int(i);
    }
    return -1;
}

void release_temp(int slot) {
    if (slot >= 0) temp_slots[std::size_t(slot)].state.store(0, std::memory_order_release);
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
            throw Error(destination_ + ": cannot write: more than " + std::to_string(max_staged_files) +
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
