// PNG encoding for 8-bit RGB: Sub-filtered rows deflated in fixed bands, the bands compressed in parallel.
#pragma once

#include <cstdint>
#include <vector>

namespace rt {

/// A complete PNG file (8-bit RGB, no interlace) of `width` x `height` pixels, rows top to bottom,
/// `rgb` holding width * height * 3 bytes. The bytes depend on the pixels only, never on how
/// many threads compressed them (the bands are a fixed number of rows; see docs/benchmarks.md).
[[nodiscard]] std::vector<std::uint8_t> encode_png_rgb8(const std::uint8_t* rgb, int width, int height);

}  // namespace rt
