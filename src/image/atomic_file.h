// Safe outputs: each file staged in an exclusive temp file beside it, all renamed together (docs/security.md, Outputs).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace rt {

/// Checks, before any work is spent, that `path` can be written by an OutputSet: its folder
/// exists, is a folder and is writable (else rt::Error(1), "<path>: cannot write: <reason>"),
/// and `path` is absent or a regular file: a folder, device, FIFO, socket or symbolic link at
/// `path` is rt::Error(2). An empty path is rt::Error(2).
void check_destination(const std::string& path);

/// True when `a` and `b` name the same file (after resolving "..", "." and symbolic links in
/// the folders): two outputs of one run must not.
[[nodiscard]] bool same_destination(const std::string& a, const std::string& b);

/// The folder a destination's temporary file is created in ("." for a bare file name).
[[nodiscard]] std::string folder_of(const std::string& path);

/// One output being written: an exclusive temporary file ".<name>.<random>" in the
/// destination's folder, created with O_CREAT|O_EXCL|O_NOFOLLOW (a name someone planted, a
/// symlink included, is never opened: another random name is tried). Until it is committed, a
/// SIGHUP, SIGINT, SIGQUIT, SIGTERM, SIGPIPE or SIGXFSZ removes it before the process dies of
/// that signal. Destroying an uncommitted StagedFile removes the temporary file; the
/// destination is never touched before commit().
class StagedFile {
public:
    /// Creates the temporary file for `destination`. Throws rt::Error(1) on failure.
    explicit StagedFile(std::string destination);
    StagedFile(const StagedFile&) = delete;
    StagedFile& operator=(const StagedFile&) = delete;
    ~StagedFile();

    /// Appends `bytes`. Throws rt::Error(1) "<destination>: cannot write: <reason>".
    void write(std::span<const std::uint8_t> bytes);
    void write(std::string_view text);
    /// Gives a replacement the replaced file's permission bits (a new file has 0666 minus the
    /// umask from the start), flushes to disk (fsync) and closes. Throws rt::Error(1). Idempotent.
    void finish();
    /// Renames the finished temporary file over the destination. Throws rt::Error(1) when the
    /// destination has meanwhile become something other than a regular file, or rename fails.
    void commit();
    /// Removes the temporary file (no-op once committed).
    void abandon() noexcept;

    [[nodiscard]] const std::string& destination() const { return destination_; }
    /// The temporary file's path ("" once committed or abandoned).
    [[nodiscard]] std::string temp_path() const;
    /// Throws rt::Error(1) unless the destination is (still) absent or a regular file.
    void check_replaceable() const;

private:
    std::string destination_;
    std::string name_;       ///< destination's file name inside the folder
    std::string temp_name_;  ///< temporary file's name inside the folder
    int dir_fd_ = -1;        ///< the folder, opened once: the temp and the rename stay in it
    int fd_ = -1;            ///< the temporary file, until finish()
    int slot_ = -1;          ///< its entry in the signal-cleanup registry
    bool committed_ = false;
};

/// All outputs of one run, committed together: stage every file first; commit() renames them
/// only when every one was written, and on any failure (or destruction without commit) every
/// temporary file is removed and every existing destination is left untouched. Future outputs
/// (AOVs, reports) join by calling stage() or add() on the run's set.
class OutputSet {
public:
    OutputSet() = default;
    OutputSet(const OutputSet&) = delete;
    OutputSet& operator=(const OutputSet&) = delete;
    ~OutputSet() { abandon(); }

    /// Opens a staged file for `destination` to be written piece by piece. Throws rt::Error(2)
    /// when another output of this set already names the same file, rt::Error(1) on failure.
    StagedFile& add(const std::string& destination);
    /// Stages the whole of `bytes` for `destination` (add + write + finish).
    void stage(const std::string& destination, std::span<const std::uint8_t> bytes);
    void stage(const std::string& destination, std::string_view text);

    /// Finishes every file, checks every destination is still absent or a regular file, then
    /// renames each over its destination in the order staged. Throws rt::Error(1) (and removes
    /// the temporary files not yet renamed) on failure. A rename can only fail here if the
    /// folder changes during the commit; outputs renamed before it stay written.
    void commit();
    /// Removes every temporary file not yet committed.
    void abandon() noexcept;

    [[nodiscard]] std::size_t size() const { return files_.size(); }

private:
    std::vector<std::unique_ptr<StagedFile>> files_;
};

/// Writes `bytes` to `path` alone through an OutputSet: all or nothing.
void write_file_atomically(const std::string& path, std::span<const std::uint8_t> bytes);

}  // namespace rt
