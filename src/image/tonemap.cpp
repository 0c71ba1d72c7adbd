// Tonemapping: linear float film to 8-bit RGB, by clamping or by the sRGB transfer curve (IEC 61966-2-1).
#include <algorithm>
#include <cmath>

#include "image/image.h"

namespace rt {

namespace {

/// One channel: NaN -> 0, clamp to [0, 1], the sRGB curve when asked, then round(255 v).
/// In double with std::pow, so the output is the same on every build: this is output, not a kernel.
std::uint8_t to_byte(float c, Tonemap tonemap) {
    double v = std::isnan(c) ? 0.0 : std::clamp(static_cast<double>(c), 0.0, 1.0);
    if (tonemap == Tonemap::srgb) v = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
    return static_cast<std::uint8_t>(std::lround(255.0 * v));
}

}  // namespace

std::vector<std::uint8_t> to_8bit(const Image& image, Tonemap tonemap) {
    std::vector<std::uint8_t> out(image.rgb.size());
    std::transform(image.rgb.begin(), image.rgb.end(), out.begin(),
                   [tonemap](float c) { return to_byte(c, tonemap); });
    return out;
}

}  // namespace rt
