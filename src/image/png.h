// PNG encoding for 8-bit RGB: Sub-filtered rows deflated in fixed bands, the bands compressed in parallel.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

namespace rt {

/// Fills rows [row0, row0 + rows) of an image, 8-bit RGB, into `rgb` (rows * width * 3 bytes).
/// Called from several threads at once, for disjoint rows.
using Rgb8Rows = std::function<void(int row0, int rows, std::uint8_t* rgb)>;

/// A complete PNG file (8-bit RGB, no interlace) of `width` x `height` pixels whose rows come
/// from `rows`, one band of rows at a time, so no whole-image 8-bit copy is ever made. The bytes
/// depend on the pixels only, never on how many threads compressed them (the bands are a fixed
/// number of rows; see docs/benchmarks.md, "Writing the picture"). At most `threads` threads
/// compress (the caller and the process's kept threads, core/worker_pool.h); 0: one per hardware thread.
[[nodiscard]] std::vector<std::uint8_t> encode_png_rows(int width, int height, const Rgb8Rows& rows, int threads = 0);

/// encode_png_rows of `rgb`, width * height * 3 bytes, rows top to bottom.
[[nodiscard]] std::vector<std::uint8_t> encode_png_rgb8(const std::uint8_t* rgb, int width, int height, int threads = 0);

}  // namespace rt
