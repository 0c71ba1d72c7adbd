// Reading an untrusted input file (scene, mesh, image): a regular file under a size limit, read whole.
#pragma once

#include <cstdint>
#include <string>

namespace rt {

/// The default limit on any one input file, 1 GiB (docs/security.md); `--max-input-size` raises it.
inline constexpr std::uint64_t default_max_input_bytes = std::uint64_t{1} << 30;

/// The limit in force for this process: default_max_input_bytes unless set_max_input_bytes changed it.
[[nodiscard]] std::uint64_t max_input_bytes();
/// Sets the limit for every input read after this call (the CLI's `--max-input-size`).
void set_max_input_bytes(std::uint64_t bytes);

/// The whole of the file at `path`, which must be a regular file (not a folder, FIFO, device or
/// socket; a symbolic link to a regular file is fine) of at most max_input_bytes().
/// `what` names the file's role in messages ("scene file", "mesh file", "image").
/// Never blocks on a FIFO (it is opened non-blocking and refused) and never reads past the limit,
/// even when the file grows while it is read. Throws rt::Error (exit code 2):
/// "PATH: cannot read WHAT: REASON".
[[nodiscard]] std::string read_input_file(const std::string& path, const char* what);

/// The same read without the exception: false with the reason ("Not a regular file", ...) in `reason`.
[[nodiscard]] bool try_read_input_file(const std::string& path, std::string& text, std::string& reason);

}  // namespace rt
