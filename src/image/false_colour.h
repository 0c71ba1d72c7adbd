// False-colour pictures of per-pixel values, with a legend drawn in a built-in 3x5 bitmap font.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "image/pfm.h"

namespace rt {

/// 8-bit RGB, row-major, 3 bytes per pixel.
struct Rgb8Image {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgb;
};

/// The colour of t in [0, 1] on the viridis map (van der Walt and Smith 2015), linearly
/// interpolated between 9 stops; t outside [0, 1] is clamped.
void viridis(double t, std::uint8_t out[3]);

/// The smallest and largest finite value of `image` (0 and 0 when there is none).
void value_range(const GreyImage& image, double& lo, double& hi);

/// "12", "0.875", "1.23e+06": how the legend prints a value (integers exactly, else 3 digits).
[[nodiscard]] std::string legend_number(double v);

/// `image` in false colour (min -> dark blue, max -> yellow; non-finite values magenta), with
/// a legend band below it: `caption`, a colour bar, and the min and max values under the bar's
/// two ends. The canvas is at least wide enough for the legend; where it is wider than the
/// image, the image is at its left on dark grey.
[[nodiscard]] Rgb8Image false_colour(const GreyImage& image, const std::string& caption);

/// Draws `text` at (x, y) (top-left of the first glyph) in the 3x5 font, each font pixel a
/// `scale` x `scale` square; characters outside the font draw as a box. Returns the x after it.
int draw_text(Rgb8Image& canvas, int x, int y, const std::string& text, int scale, const std::uint8_t rgb[3]);

/// Width in pixels of `text` drawn at `scale` (4 * scale per character, less the last gap).
[[nodiscard]] int text_width(const std::string& text, int scale);

/// PNG bytes of `image` (stb_image_write).
[[nodiscard]] std::vector<std::uint8_t> encode_png(const Rgb8Image& image);

}  // namespace rt
