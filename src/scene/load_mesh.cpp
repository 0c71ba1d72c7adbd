// Mesh objects: an OBJ file's triangles, scaled, rotated about y and translated into the scene.
#include "scene/load_mesh.h"

#include <string>

namespace rt {

std::size_t append_mesh(const JsonReader& reader, const JsonNode& mesh, [[maybe_unused]] std::uint32_t material,
                        [[maybe_unused]] Triangles& triangles) {
    [[maybe_unused]] const std::string file = reader.string(reader.member(mesh, "file"));
    if (const auto scale = reader.find(mesh, "scale")) (void)reader.positive(*scale);
    if (const auto rotate_y = reader.find(mesh, "rotate_y")) (void)reader.number(*rotate_y);
    if (const auto translate = reader.find(mesh, "translate")) (void)reader.float3(*translate);
    reader.fail(mesh, mesh.path + ": mesh objects are not supported yet (they arrive with the BVH)");
}

}  // namespace rt
