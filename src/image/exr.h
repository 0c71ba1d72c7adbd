// OpenEXR output: the linear film as 32-bit float RGB, ZIP-compressed (OpenEXR 3, Debian libopenexr-dev).
#pragma once

#include <cstdint>
#include <vector>

#include "image/image.h"

namespace rt {

/// True when this build links OpenEXR (CMake found it); `.exr` output is refused otherwise.
[[nodiscard]] bool exr_supported();

/// A complete OpenEXR file of `image`: channels R, G, B as FLOAT (the film's values exactly, no
/// tonemap; NaN written as 0), scan lines, ZIP compression. Empty when OpenEXR is not built in.
[[nodiscard]] std::vector<std::uint8_t> encode_exr(const Image& image);

}  // namespace rt
