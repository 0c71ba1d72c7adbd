// PNG encoding for 8-bit RGB: Sub-filtered rows deflated in bands sized by the image, compressed in parallel.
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
/// depend on the pixels only, never on how many threads compressed them (the bands' rows depend
/// on the width and height alone, png_bands; see docs/benchmarks.md, "Writing the picture"). At most
/// `threads` threads compress (the caller and the process's kept threads, core/worker_pool.h); 0: one per hardware thread.
[[nodiscard]] std::vector<std::uint8_t> encode_png_rows(int width, int height, const Rgb8Rows& rows, int threads = 0);

/// Rows per deflated band at most for an image `width` pixels wide: as many rows (filter byte
/// and 3 * width bytes each) as fit in 65024 bytes, below the 65274 bytes after which zlib slides
/// its window (png.cpp), but at least 1 and at most 64.
[[nodiscard]] int png_band_rows(int width);

/// How many deflated bands a `width` x `height` image is cut into: ceil(height / png_band_rows(width)),
/// one more if that is odd and above 1, so that two threads get equal halves.
[[nodiscard]] int png_bands(int width, int height);

/// The first row of band `band` of `bands` (band == bands: `height`): floor(band * height / bands),
/// so the bands differ by at most one row and none has more than png_band_rows rows.
[[nodiscard]] int png_band_start(int height, int bands, int band);

/// The Adler-32 checksum (RFC 1950, zlib's adler32) of `size` bytes at `data`, continuing from
/// `adler` (1 to start): the same value as zlib's, about 4x faster (png.cpp; docs/benchmarks.md,
/// "Small frames and two threads, session 10").
[[nodiscard]] std::uint32_t adler32_update(std::uint32_t adler, const std::uint8_t* data, std::size_t size);

/// encode_png_rows of `rgb`, width * height * 3 bytes, rows top to bottom.
[[nodiscard]] std::vector<std::uint8_t> encode_png_rgb8(const std::uint8_t* rgb, int width, int height, int threads = 0);

}  // namespace rt
