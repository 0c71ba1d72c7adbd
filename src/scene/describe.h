// A readable summary of a loaded Scene: what `raylanes info SCENE` prints.
#pragma once

#include <ostream>

#include "scene/scene.h"

namespace rt {

/// The smallest axis-aligned box holding every sphere (center +- radius) and triangle vertex.
/// `empty` is true, and min/max meaningless, for a scene without objects.
struct SceneBounds {
    Float3 min, max;
    bool empty = true;
};

/// The bounds of `scene`'s spheres and triangles.
[[nodiscard]] SceneBounds scene_bounds(const Scene& scene);

/// Prints, as plain text with one item per line: the file, camera and render settings, the
/// counts of spheres, triangles (and skipped degenerate mesh triangles), materials by type and
/// lights by type, the bounding box, and each material's name, type and parameters.
void describe_scene(const Scene& scene, std::ostream& out);

}  // namespace rt
