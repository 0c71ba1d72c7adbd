// OpenEXR output: the linear film as 32-bit float RGB, ZIP-compressed (OpenEXR 3, Debian libopenexr-dev).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "image/image.h"

namespace rt {

/// True when `.exr` can be written: this build has OpenEXR (CMake found it) and its module,
/// raylanes_exr.so next to the executable, loads. Only the first call opens the module, so a
/// run that writes no `.exr` never loads OpenEXR. `.exr` output is refused otherwise.
[[nodiscard]] bool exr_supported();

/// Why `.exr` cannot be written (one line, without a path), or empty when it can.
[[nodiscard]] std::string exr_unavailable();

/// A complete OpenEXR file of `image`: channels R, G, B as FLOAT (the film's values exactly, no
/// tonemap; NaN written as 0), scan lines, ZIP compression. Empty when !exr_supported();
/// throws rt::Error (exit 1) with OpenEXR's message when encoding fails.
[[nodiscard]] std::vector<std::uint8_t> encode_exr(const Image& image);

}  // namespace rt
