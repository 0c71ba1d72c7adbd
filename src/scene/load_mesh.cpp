// Mesh objects: an OBJ file's triangles (scene/obj_parse.h), scaled, rotated about y and translated into the scene.
#include "scene/load_mesh.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include "core/input_file.h"
#include "scene/append_triangle.h"
#include "scene/obj_parse.h"
#include "scene/name_suggestions.h"

namespace rt {

namespace {

/// The mesh's placement: v -> translate + rotate_y(scale * v), evaluated in double.
struct Placement {
    double scale = 1.0;
    double cos_y = 1.0, sin_y = 0.0;
    double tx = 0.0, ty = 0.0, tz = 0.0;
};

/// cos and sin of `degrees`, exact at multiples of 90 (so rotate_y 90 maps x to -z exactly).
void cos_sin_degrees(double degrees, double& c, double& s) {
    double r = std::fmod(degrees, 360.0);
    if (r < 0.0) r += 360.0;
    const double quarter = std::round(r / 90.0);
    const double radians = (r - 90.0 * quarter) * (3.14159265358979323846 / 180.0);
    const double c0 = std::cos(radians), s0 = std::sin(radians);
    switch (static_cast<int>(quarter) % 4) {
    case 0: c = c0; s = s0; break;
    case 1: c = -s0; s = c0; break;
    case 2: c = -c0; s = -s0; break;
    default: c = s0; s = -c0; break;
    }
}

/// Right-handed rotation about +y: x' = x cos + z sin, z' = -x sin + z cos; rounded to float once.
Float3 place(const Placement& p, float x, float y, float z) {
    const double sx = p.scale * x, sy = p.scale * y, sz = p.scale * z;
    return {static_cast<float>(p.tx + (sx * p.cos_y + sz * p.sin_y)), static_cast<float>(p.ty + sy),
            static_cast<float>(p.tz + (-sx * p.sin_y + sz * p.cos_y))};
}

/// Normal (x, y, z) rotated about +y like the vertices (a uniform scale and a translation leave
/// a normal's direction alone), normalized in double, rounded to float; false when it has no
/// direction (zero length or not finite).
bool place_normal(const Placement& p, const float* n, Float3& out) {
    const double x = double(n[0]) * p.cos_y + double(n[2]) * p.sin_y, y = n[1], z = -double(n[0]) * p.sin_y + double(n[2]) * p.cos_y;
    const double length = std::sqrt(x * x + y * y + z * z);
    if (!(length > 0.0) || !std::isfinite(length)) return false;
    out = {static_cast<float>(x / length), static_cast<float>(y / length), static_cast<float>(z / length)};
    return true;
}

/// "1 vertex", "3 vertices".
std::string count_of(std::size_t n, const char* one, const char* many) {
    return std::to_string(n) + " " + (n == 1 ? one : many);
}

bool is_finite(const Float3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

/// Room for `more` triangles, growing geometrically (a scene of many meshes appends often).
void reserve_more(Triangles& t, std::size_t more) {
    const std::size_t needed = t.size() + more;
    if (t.material.capacity() >= needed) return;
    const std::size_t capacity = std::max(needed, 2 * t.material.capacity());
    for (std::vector<float>* v : {&t.ax, &t.ay, &t.az, &t.bx, &t.by, &t.bz, &t.cx, &t.cy, &t.cz, &t.nx, &t.ny, &t.nz})
        v->reserve(capacity);
    t.material.reserve(capacity);
}

/// A parsed OBJ file and the text it came from.
struct ParsedObj {
    std::string text;
    ObjMesh mesh;
    std::string error;  ///< "" when it parsed
};

/// Parses `text`, or returns the parse of the same text at the same path from a small
/// per-thread cache: a scene that places one mesh many times (bench/bunny_field_1M) parses it
/// once. Comparing the whole text keeps the cache exact when a file changes between loads.
std::shared_ptr<const ParsedObj> parse_cached(const std::string& path, std::string text) {
    thread_local std::vector<std::pair<std::string, std::shared_ptr<const ParsedObj>>> cache;
    for (const auto& [p, parsed] : cache)
        if (p == path && parsed->text == text) return parsed;
    auto parsed = std::make_shared<ParsedObj>();
    parsed->text = std::move(text);
    try {
        parsed->error = parse_obj(parsed->text, parsed->mesh);
    } catch (const std::bad_alloc&) {
        parsed->error = "out of memory while parsing";
    }
    if (!parsed->error.empty()) parsed->mesh = ObjMesh{};
    cache.emplace_back(path, parsed);
    if (cache.size() > 4) cache.erase(cache.begin());
    return parsed;
}

/// The shading normals of mesh triangle `t`, just appended as the last of `triangles`, when all
/// three of its corners name a normal with a direction; otherwise it stays flat.
void append_shading_normals(const ObjMesh& obj, const Placement& placement, std::size_t t, const Triangles& triangles,
                            TriangleShadingNormals& normals) {
    Float3 n[3];
    for (int k = 0; k < 3; ++k) {
        const std::uint32_t i = obj.corner_normals[3 * t + std::size_t(k)];
        if (i == ObjMesh::no_normal || !place_normal(placement, &obj.normals[3 * std::size_t{i}], n[k])) return;
    }
    normals.resize(triangles.size() - 1);
    normals.resize(triangles.size(), n[0], n[1], n[2], 1);
}

}  // namespace

std::size_t append_mesh(const JsonReader& reader, const JsonNode& mesh, std::uint32_t material,
                        Triangles& triangles, TriangleShadingNormals& normals) {
    const JsonNode file_node = reader.member(mesh, "file");
    const std::string file = reader.string(file_node);
    Placement placement;
    if (const auto scale = reader.find(mesh, "scale")) placement.scale = reader.positive(*scale);
    if (const auto rotate_y = reader.find(mesh, "rotate_y"))
        cos_sin_degrees(reader.number(*rotate_y), placement.cos_y, placement.sin_y);
    if (const auto translate = reader.find(mesh, "translate")) {
        const Float3 t = reader.float3(*translate);
        placement.tx = t.x;
        placement.ty = t.y;
        placement.tz = t.z;
    }
    bool smooth = true;
    if (const auto smooth_node = reader.find(mesh, "smooth")) smooth = reader.boolean(*smooth_node);

    const auto fail = [&](const std::string& what) {
        reader.fail(file_node, file_node.path + ": cannot load mesh " + quote_name(file) + ": " + what);
    };
    const std::string path = (std::filesystem::path(reader.file()).parent_path() / file).string();
    std::string text, read_error;
    if (!try_read_input_file(path, text, read_error)) fail("cannot read " + path + ": " + read_error);

    const std::shared_ptr<const ParsedObj> parsed = parse_cached(path, std::move(text));
    if (!parsed->error.empty()) fail(parsed->error);
    const ObjMesh& obj = parsed->mesh;
    const std::size_t vertex_count = obj.vertex_count();

    // Every vertex placed once; a triangle's corners are checked for finiteness when used.
    std::vector<Float3> placed(vertex_count);
    for (std::size_t i = 0; i < vertex_count; ++i)
        placed[i] = place(placement, obj.positions[3 * i], obj.positions[3 * i + 1], obj.positions[3 * i + 2]);
    const auto corner = [&](std::uint32_t index) -> const Float3& {
        const Float3& v = placed[index];
        if (!is_finite(v))
            fail("vertex " + std::to_string(std::size_t{index} + 1) +
                 " is not finite in 32-bit floats (after scale, rotate_y and translate)");
        return v;
    };

    const std::size_t read = obj.triangle_count();
    reserve_more(triangles, read);
    std::size_t appended = 0, zero_area = 0;
    for (std::size_t t = 0; t < read; ++t) {
        const std::uint32_t* index = &obj.corners[3 * t];
        const Float3 &a = corner(index[0]), &b = corner(index[1]), &c = corner(index[2]);
        switch (append_triangle(triangles, a, b, c, material)) {
        case TriangleShape::ok:
            ++appended;
            if (smooth && !obj.corner_normals.empty()) append_shading_normals(obj, placement, t, triangles, normals);
            break;
        case TriangleShape::zero_area: ++zero_area; break;
        case TriangleShape::not_finite:
            fail("triangle " + std::to_string(t + 1) + " (vertices " + std::to_string(std::size_t{index[0]} + 1) + ", " +
                 std::to_string(std::size_t{index[1]} + 1) + ", " + std::to_string(std::size_t{index[2]} + 1) +
                 ") has a normal that is not finite in 32-bit floats (coordinates too large)");
        }
    }
    if (read == 0)
        fail(obj.polygon_triangles == 0 && obj.short_faces == 0
                 ? "no triangles: the file has " + count_of(vertex_count, "vertex", "vertices") + " and no faces"
                 : "no triangles: none of its faces has 3 or more vertices that tinyobjloader could triangulate");
    if (appended == 0)
        fail(read == 1 ? std::string("its only triangle is degenerate (zero area)")
                       : "all " + std::to_string(read) + " of its triangles are degenerate (zero area)");
    // Skipped: faces of fewer than 3 vertices, triangles with no area, and the triangles of a
    // polygon that ear clipping gave up on (it can, on concave polygons; obj_triangulate.h).
    const std::size_t unclipped = obj.polygon_triangles > read ? obj.polygon_triangles - read : 0;
    return obj.short_faces + zero_area + unclipped;
}

}  // namespace rt
