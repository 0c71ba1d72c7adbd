// Images: linear float RGB film output, tonemapping to 8 bits, PNG/PPM/HDR writers and readers.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "scene/scene.h"

namespace rt {

/// Linear RGB, row-major, pixel (0,0) top-left, 3 floats per pixel.
struct Image {
    int width = 0, height = 0;
    std::vector<float> rgb;
};

/// 8-bit RGB: round(255 * clamp(c, 0, 1)) per channel, after the sRGB curve when `tonemap` is srgb.
[[nodiscard]] std::vector<std::uint8_t> to_8bit(const Image& image, Tonemap tonemap);

/// Writes `image` as PNG, PPM (P6) or Radiance HDR (linear float), chosen by the extension of
/// `path` (.png, .ppm, .hdr; case-insensitive). The file is written to a temporary file in the
/// same folder and renamed over `path`, so on failure no file appears and an existing one is
/// untouched. Throws rt::Error(exit code 1) when writing fails, (exit code 2) for an unknown extension.
void write_image(const std::string& path, const Image& image, Tonemap tonemap);

/// Checks that `path` has a known extension and that its folder exists and is writable,
/// before any render time is spent. Throws rt::Error like write_image.
void check_output_path(const std::string& path);

/// Reads a PNG, PPM (P6) or HDR file. 8-bit formats come back as c/255; HDR as stored.
/// `is_hdr` tells which. Throws rt::Error(exit code 2) naming the file when it can't.
[[nodiscard]] Image read_image(const std::string& path, bool* is_hdr = nullptr);
/// read_image on the bytes of a file already in memory; `name` stands for the file in messages.
[[nodiscard]] Image decode_image(const std::string& bytes, const std::string& name, bool* is_hdr = nullptr);

/// What `raylanes diff` prints.
struct ImageDiff {
    long long differing_pixels = 0;  ///< pixels with any channel different
    double max_diff = 0;             ///< largest channel difference, in 8-bit units (0..255) for LDR, linear for HDR
    double psnr_db = 0;              ///< infinity when identical
};

/// Compares two images of the same size (throws rt::Error(2) if sizes differ).
/// Both 8-bit: differences in 8-bit steps; otherwise on the linear floats.
[[nodiscard]] ImageDiff diff_images(const Image& a, const Image& b, bool hdr);

}  // namespace rt
