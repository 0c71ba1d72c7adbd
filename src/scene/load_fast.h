// The fast path for big scenes: plain sphere and triangle objects read in one pass, everything else left to the exact reader (load.h).
#pragma once

#include <optional>
#include <string>

#include "scene/scene.h"

namespace rt {

/// The scene `text` describes, when the fast path can read it; std::nullopt when the exact
/// reader (parse_scene) must decide, which it then does with its usual messages.
///
/// The fast path reads the `objects` array itself, in one pass without a DOM, and gives every
/// other member to parse_scene with `"objects": []` in its place. It takes only plain input:
/// ASCII text, no BOM, objects that are `sphere`s or `triangle`s with exactly their keys,
/// each once, strings without escapes, JSON numbers, whitespace but no comments inside the
/// array (comments elsewhere are parse_scene's to judge); and only valid input: every value
/// passes the same checks as in parse_scene (finite as 32-bit floats, radius > 0, a defined
/// material, a triangle with a normal), and parse_scene accepts the rest. Anything else, any
/// error at all, or an empty or absent `objects` array: std::nullopt. So the result is always
/// the Scene parse_scene would return, and every message comes from parse_scene.
[[nodiscard]] std::optional<Scene> parse_scene_fast(const std::string& text, const std::string& path);

}  // namespace rt
