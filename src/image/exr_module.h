// The one entry point of raylanes_exr.so, the OpenEXR encoder module (src/image/exr_module.cpp), as image/exr.cpp calls it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

/// Encodes `width` x `height` float RGB pixels (`rgb`, row-major, 3 per pixel) as a complete
/// OpenEXR file in `out` (NaN written as 0). Returns 1, or 0 with OpenEXR's message in `error`.
using RtExrEncode = int (*)(const float* rgb, int width, int height, std::vector<std::uint8_t>* out, std::string* error);

/// The name under which the module exports its RtExrEncode.
inline constexpr const char* rt_exr_encode_symbol = "rt_exr_encode";
