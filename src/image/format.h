// Image file formats: which writer or reader a path's extension selects.
#pragma once

#include <string>

namespace rt {

enum class ImageFormat { png, ppm, hdr, exr };

/// The format named by the extension of `path` (.png, .ppm, .hdr, .exr; case-insensitive).
/// Throws rt::Error(exit code 2) naming the file and listing the known extensions otherwise.
[[nodiscard]] ImageFormat image_format(const std::string& path);

}  // namespace rt
