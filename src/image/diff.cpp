// Image comparison: differing pixels, largest channel difference and PSNR, for `raylanes diff`.
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "image/image.h"

namespace rt {

namespace {

std::string size_of(const Image& image) {
    return std::to_string(image.width) + "x" + std::to_string(image.height);
}

/// The 8-bit value a channel is stored as: round(255 c), c clamped to [0, 1], NaN as 0.
double to_step(float c) {
    return std::isnan(c) ? 0.0 : std::round(255.0 * std::clamp(static_cast<double>(c), 0.0, 1.0));
}

/// |a - b| on linear values; equal values (infinities, both NaN) differ by 0, NaN against a number by inf.
double linear_difference(float a, float b) {
    if (a == b || (std::isnan(a) && std::isnan(b))) return 0.0;
    const double d = std::abs(static_cast<double>(a) - static_cast<double>(b));
    return std::isnan(d) ? std::numeric_limits<double>::infinity() : d;
}

}  // namespace

ImageDiff diff_images(const Image& a, const Image& b, bool hdr) {
    if (a.width != b.width || a.height != b.height)
        throw Error("image sizes differ: " + size_of(a) + " vs " + size_of(b), 2);
    const std::size_t n = std::size_t(std::max(a.width, 0)) * std::size_t(std::max(a.height, 0)) * 3;
    if (a.rgb.size() != n || b.rgb.size() != n)
        throw Error("a " + size_of(a) + " image needs " + std::to_string(n) + " values, got " +
                        std::to_string(a.rgb.size()) + " and " + std::to_string(b.rgb.size()),
                    2);

    ImageDiff diff;
    double sum_squares = 0;
    for (std::size_t pixel = 0; pixel < n; pixel += 3) {
        bool differs = false;
        for (std::size_t i = pixel; i < pixel + 3; ++i) {
            const double d = hdr ? linear_difference(a.rgb[i], b.rgb[i])
                                 : std::abs(to_step(a.rgb[i]) - to_step(b.rgb[i]));
            differs = differs || d > 0;
            diff.max_diff = std::max(diff.max_diff, d);
            sum_squares += d * d;
        }
        if (differs) ++diff.differing_pixels;
    }
    const double peak = hdr ? 1.0 : 255.0;
    diff.psnr_db = sum_squares == 0 ? std::numeric_limits<double>::infinity()
                                    : 10.0 * std::log10(peak * peak / (sum_squares / static_cast<double>(n)));
    return diff;
}

}  // namespace rt
