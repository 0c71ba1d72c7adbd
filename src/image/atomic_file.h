// Atomic file replacement: write a temporary file in the target's folder, then rename it over.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace rt {

/// Replaces `path` with `bytes`, all or nothing: the bytes go to a hidden temporary file in the
/// same folder (".<name>.XXXXXX"), which is flushed to disk and renamed over `path`. On any failure
/// the temporary file is removed, an existing `path` is left untouched, and rt::Error(exit code 1)
/// is thrown: "<path>: cannot write: <reason>". A new file gets mode 0666 minus the umask; a
/// replaced one keeps its permission bits.
void write_file_atomically(const std::string& path, const std::vector<std::uint8_t>& bytes);

/// The folder `write_file_atomically` creates its temporary file in ("." for a bare file name).
[[nodiscard]] std::string folder_of(const std::string& path);

}  // namespace rt
