// Scene loading: JSON (with comments) -> validated Scene, or an rt::Error naming file:line:col.
#pragma once

#include <string>

#include "scene/scene.h"

namespace rt {

/// Reads and validates a scene file. Relative mesh paths are resolved against the file's folder.
/// Throws rt::Error (exit code 2) for unreadable files, malformed JSON (with line and column),
/// unknown keys (with the nearest valid key), missing keys, wrong types, out-of-range values,
/// undefined materials, degenerate triangles; the message starts with "PATH:LINE:COL: ".
[[nodiscard]] Scene load_scene_file(const std::string& path);

/// Parses scene text; `path` is used in messages and to resolve relative paths.
[[nodiscard]] Scene parse_scene(const std::string& text, const std::string& path);

}  // namespace rt
