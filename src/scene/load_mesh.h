// Mesh objects: an OBJ file's triangles, scaled, rotated about y and translated into the scene.
#pragma once

#include <cstddef>
#include <cstdint>

#include "scene/json_reader.h"
#include "scene/scene.h"

namespace rt {

/// Appends the triangles of the `mesh` object `mesh` (whose key set the caller has checked)
/// with material index `material` to `triangles`, reading its `file` relative to the folder of
/// reader.file(), each vertex v becoming translate + rotate_y(scale * v) (degrees, about +y).
/// Degenerate mesh triangles are skipped, not errors; returns how many were skipped. Triangles
/// whose three corners name `vn` normals get them in `normals` (rotated like the vertices,
/// unit), unless the mesh says `"smooth": false`; `normals` is only grown (resize pads it).
/// Throws rt::Error at the offending value for a bad `file` (unreadable, malformed, no
/// triangles, indices out of range), `scale`, `rotate_y` or `translate`.
[[nodiscard]] std::size_t append_mesh(const JsonReader& reader, const JsonNode& mesh, std::uint32_t material,
                                      Triangles& triangles, TriangleShadingNormals& normals);

}  // namespace rt
