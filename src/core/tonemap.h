// Tonemap: how linear film values become 8-bit output (image/tonemap.cpp); chosen by the scene's render block.
#pragma once

#include <cstdint>

namespace rt {

/// clamp: round(255 * clamp(c, 0, 1)); srgb: the same after the sRGB transfer curve
/// (docs/scene-format.md, "Film and tonemap").
enum class Tonemap : std::uint8_t { clamp, srgb };

}  // namespace rt
