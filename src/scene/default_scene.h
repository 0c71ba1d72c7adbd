// The built-in default scene rendered by a bare `raylanes` (scenes/showcase.json).
#pragma once

namespace rt {

/// The text of scenes/showcase.json as it was when the binary was built.
[[nodiscard]] const char* default_scene_json();

}  // namespace rt
