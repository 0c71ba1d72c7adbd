// Portable Float Map (greyscale "Pf", little-endian): the raw values of an AOV.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace rt {

/// One float per pixel, row-major, pixel (0,0) top-left.
struct GreyImage {
    int width = 0, height = 0;
    std::vector<float> values;
};

/// The PFM bytes of `image`: header "Pf\n<width> <height>\n-1.0\n" (negative scale:
/// little-endian), then the rows bottom to top, as the format stores them (Paul Debevec's
/// description of PFM; netpbm's pfm(5)). Values are stored as they are, NaN included.
[[nodiscard]] std::vector<std::uint8_t> encode_pfm(const GreyImage& image);

/// Parses greyscale PFM bytes of either byte order back into an image (rows top to bottom).
/// Throws rt::Error (exit code 2) "<name>: not a greyscale PFM: <reason>" on malformed input.
[[nodiscard]] GreyImage decode_pfm(const std::string& bytes, const std::string& name);

}  // namespace rt
