// Mesh objects: an OBJ file's triangles (read by tinyobjloader), scaled, rotated about y and translated into the scene.
#include "scene/load_mesh.h"

#include <tiny_obj_loader.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <new>
#include <sstream>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/input_file.h"
#include "scene/append_triangle.h"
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

/// "1 vertex", "3 vertices".
std::string count_of(std::size_t n, const char* one, const char* many) {
    return std::to_string(n) + " " + (n == 1 ? one : many);
}

bool is_finite(const Float3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

/// The first non-empty line of a message, trimmed (tinyobjloader ends its messages with newlines).
std::string first_line(const std::string& message) {
    std::istringstream lines(message);
    std::string line;
    while (std::getline(lines, line)) {
        const auto begin = line.find_first_not_of(" \t\r.");
        if (begin == std::string::npos) continue;
        const auto end = line.find_last_not_of(" \t\r");
        return line.substr(begin, end - begin + 1);
    }
    return "";
}

/// What the face lines of an OBJ text say, read with tinyobjloader's rules (lines end at \n,
/// \r\n or \r; `v` and `f` must be followed by a space or tab; the vertex index is the integer
/// before any `/`; a negative index counts back from the vertices read so far).
struct FaceScan {
    std::size_t vertices = 0;           ///< `v` lines
    std::size_t short_faces = 0;        ///< faces with fewer than 3 vertices
    std::size_t polygon_triangles = 0;  ///< sum of n - 2 over faces with n >= 3 vertices
    std::size_t bad_line = 0;           ///< the first line with an out-of-range vertex index, or 0
    std::string bad_index;              ///< that index, as written
};

/// Calls `visit(line_number, line)` for each line of `text`, each cut at its first NUL as a C string would be.
template <class Visit>
void for_each_line(std::string_view text, Visit&& visit) {
    std::size_t line_number = 0, begin = 0;
    while (begin < text.size()) {
        std::size_t end = text.find_first_of("\r\n", begin);
        if (end == std::string_view::npos) end = text.size();
        std::string_view line = text.substr(begin, end - begin);
        line = line.substr(0, line.find('\0'));
        visit(++line_number, line);
        begin = end + 1;
        if (end < text.size() && text[end] == '\r' && begin < text.size() && text[begin] == '\n') ++begin;
    }
}

/// `line` after its leading blanks, if it is the command `name` followed by a blank; else empty.
std::string_view command_arguments(std::string_view line, std::string_view name) {
    const std::size_t start = line.find_first_not_of(" \t");
    if (start == std::string_view::npos) return {};
    line.remove_prefix(start);
    if (line.size() <= name.size() || line.substr(0, name.size()) != name) return {};
    const char blank = line[name.size()];
    if (blank != ' ' && blank != '\t') return {};
    line.remove_prefix(name.size());
    return line.empty() ? std::string_view(" ") : line;  // non-empty: the command was there
}

FaceScan scan_faces(std::string_view text) {
    FaceScan scan;
    for_each_line(text, [&](std::size_t, std::string_view line) {
        if (!command_arguments(line, "v").empty()) ++scan.vertices;
    });
    std::size_t vertices_so_far = 0;
    for_each_line(text, [&](std::size_t line_number, std::string_view line) {
        if (!command_arguments(line, "v").empty()) {
            ++vertices_so_far;
            return;
        }
        const std::string_view args = command_arguments(line, "f");
        if (args.empty()) return;
        std::size_t corners = 0, pos = 0;
        while ((pos = args.find_first_not_of(" \t", pos)) != std::string_view::npos) {
            const std::size_t end = std::min(args.find_first_of(" \t", pos), args.size());
            const std::string token(args.substr(pos, end - pos));
            pos = end;
            ++corners;
            const long index = std::strtol(token.c_str(), nullptr, 10);
            const bool in_range = index > 0 ? static_cast<std::size_t>(index) <= scan.vertices
                                            : index < 0 && static_cast<std::size_t>(-(index + 1)) < vertices_so_far;
            if (index != 0 && !in_range && scan.bad_line == 0) {
                scan.bad_line = line_number;
                scan.bad_index = token.substr(0, token.find('/'));
            }
        }
        if (corners < 3) ++scan.short_faces;
        else scan.polygon_triangles += corners - 2;
    });
    return scan;
}

/// What tinyobjloader returns: the vertex positions (3 floats each) and the triangulated faces.
struct Obj {
    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
};

/// Parses `text` with tinyobjloader (polygons triangulated, no materials); "" or why it failed.
std::string parse_obj(const std::string& text, Obj& obj) {
    std::vector<tinyobj::material_t> materials;
    std::string warnings, errors;
    bool ok = false;
    try {
        std::istringstream stream(text);
        ok = tinyobj::LoadObj(&obj.attrib, &obj.shapes, &materials, &warnings, &errors, &stream,
                              /*readMatFn=*/nullptr, /*triangulate=*/true, /*default_vcols_fallback=*/false);
    } catch (const std::bad_alloc&) {
        return "out of memory while parsing";
    } catch (const std::exception& e) {
        return std::string("tinyobjloader failed: ") + e.what();
    }
    if (!ok || !errors.empty()) {
        const std::string what = first_line(errors);
        return what.empty() ? "tinyobjloader could not parse it" : what;
    }
    // Missing materials and empty group names are harmless here (the scene gives the material);
    // normal and texture-coordinate indices are never read. Vertex indices are checked by the caller.
    return "";
}

/// A parsed OBJ file and the text it came from.
struct ParsedObj {
    std::string text;
    Obj obj;
    FaceScan scan;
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
    parsed->error = parse_obj(parsed->text, parsed->obj);
    if (parsed->error.empty()) parsed->scan = scan_faces(parsed->text);
    cache.emplace_back(path, parsed);
    if (cache.size() > 4) cache.erase(cache.begin());
    return parsed;
}

}  // namespace

std::size_t append_mesh(const JsonReader& reader, const JsonNode& mesh, std::uint32_t material,
                        Triangles& triangles) {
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

    const auto fail = [&](const std::string& what) {
        reader.fail(file_node, file_node.path + ": cannot load mesh " + quote_name(file) + ": " + what);
    };
    const std::string path = (std::filesystem::path(reader.file()).parent_path() / file).string();
    std::string text, read_error;
    if (!try_read_input_file(path, text, read_error)) fail("cannot read " + path + ": " + read_error);

    const std::shared_ptr<const ParsedObj> parsed = parse_cached(path, std::move(text));
    if (!parsed->error.empty()) fail(parsed->error);
    const Obj& obj = parsed->obj;
    const FaceScan& scan = parsed->scan;
    const std::size_t vertex_count = obj.attrib.vertices.size() / 3;
    if (scan.bad_line != 0)
        fail("line " + std::to_string(scan.bad_line) + ": face vertex index " + scan.bad_index +
             " is out of range (the file has " + count_of(vertex_count, "vertex", "vertices") + ")");

    // Every vertex placed once; a triangle's corners are looked up after their index is checked.
    std::vector<Float3> placed(vertex_count);
    for (std::size_t i = 0; i < vertex_count; ++i)
        placed[i] = place(placement, obj.attrib.vertices[3 * i], obj.attrib.vertices[3 * i + 1],
                          obj.attrib.vertices[3 * i + 2]);
    const auto corner = [&](const tinyobj::index_t& index) -> const Float3& {
        if (index.vertex_index < 0 || static_cast<std::size_t>(index.vertex_index) >= vertex_count)
            fail("a face refers to vertex " + std::to_string(index.vertex_index + 1) + ", but the file has " +
                 count_of(vertex_count, "vertex", "vertices"));
        const Float3& v = placed[static_cast<std::size_t>(index.vertex_index)];
        if (!is_finite(v))
            fail("vertex " + std::to_string(index.vertex_index + 1) +
                 " is not finite in 32-bit floats (after scale, rotate_y and translate)");
        return v;
    };

    std::size_t read = 0, appended = 0, zero_area = 0;
    for (const tinyobj::shape_t& shape : obj.shapes) {
        const std::vector<tinyobj::index_t>& indices = shape.mesh.indices;
        if (indices.size() % 3 != 0) fail("tinyobjloader returned a face that is not a triangle");
        for (std::size_t i = 0; i < indices.size(); i += 3, ++read) {
            const Float3 &a = corner(indices[i]), &b = corner(indices[i + 1]), &c = corner(indices[i + 2]);
            switch (append_triangle(triangles, a, b, c, material)) {
            case TriangleShape::ok: ++appended; break;
            case TriangleShape::zero_area: ++zero_area; break;
            case TriangleShape::not_finite:
                fail("triangle " + std::to_string(read + 1) + " (vertices " + std::to_string(indices[i].vertex_index + 1) +
                     ", " + std::to_string(indices[i + 1].vertex_index + 1) + ", " +
                     std::to_string(indices[i + 2].vertex_index + 1) +
                     ") has a normal that is not finite in 32-bit floats (coordinates too large)");
            }
        }
    }
    if (read == 0)
        fail(scan.polygon_triangles == 0 && scan.short_faces == 0
                 ? "no triangles: the file has " + count_of(vertex_count, "vertex", "vertices") + " and no faces"
                 : "no triangles: none of its faces has 3 or more vertices that tinyobjloader could triangulate");
    if (appended == 0)
        fail(read == 1 ? std::string("its only triangle is degenerate (zero area)")
                       : "all " + std::to_string(read) + " of its triangles are degenerate (zero area)");
    // Skipped: faces of fewer than 3 vertices, triangles with no area, and the triangles of a
    // polygon that tinyobjloader's ear clipping gave up on (it can, on concave polygons).
    const std::size_t unclipped = scan.polygon_triangles > read ? scan.polygon_triangles - read : 0;
    return scan.short_faces + zero_area + unclipped;
}

}  // namespace rt
