// Wavefront OBJ text -> vertex positions and triangles, read strictly (docs/scene-format.md, mesh).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace rt {

/// What a mesh file holds for the renderer: positions and triangles, in file order.
struct ObjMesh {
    std::vector<float> positions;         ///< x, y, z of each `v` line, as written (rounded to float)
    std::vector<std::uint32_t> corners;   ///< three 0-based vertex indices per triangle, faces in file order
    std::vector<float> normals;           ///< x, y, z of each `vn` line, as written (rounded to float)
    /// Per entry of `corners`: the 0-based `vn` index of that corner (`i//k`, `i/j/k`), or
    /// no_normal; empty when no face corner names a normal.
    std::vector<std::uint32_t> corner_normals;
    static constexpr std::uint32_t no_normal = 0xffffffffu;
    std::size_t short_faces = 0;          ///< faces with fewer than 3 vertices (skipped)
    std::size_t polygon_triangles = 0;    ///< sum of n - 2 over the faces with n >= 3 vertices
    [[nodiscard]] std::size_t vertex_count() const { return positions.size() / 3; }
    [[nodiscard]] std::size_t triangle_count() const { return corners.size() / 3; }
};

/// Parses OBJ `text` into `mesh`; returns "" or what is wrong, "line N: ...", N counting from 1.
///
/// Lines end at \n, \r\n or \r; blanks are spaces and tabs; `#` starts a comment. Read:
/// `v x y z` (optionally `w`, or `r g b` vertex colours), `vn x y z`, `vt u [v [w]]`, whose
/// numbers must be finite decimal numbers (`[+-]digits[.digits][e[+-]digits]`, also `.5`
/// and `5.`) with nothing else on the line; and `f` lines of corners `i`, `i/j`, `i//k` or
/// `i/j/k`, each a non-zero integer, negative ones counting back from the vertices (normals,
/// for k) read so far; a normal index k out of range leaves that corner without a normal.
/// Every other line (g, o, s, usemtl, mtllib, l, p, ...) is ignored. A NUL byte anywhere is an
/// error (not a text file). Syntax errors stop the parse at their line; a vertex index out of
/// range is reported, at the first line that has one, once the whole file is read.
/// Faces of 4 vertices are split along their shorter diagonal, larger polygons by
/// tinyobjloader 2.0's ear clipping (see obj_triangulate.h), so the triangles are the ones
/// tinyobjloader gave; faces of more than max_face_vertices vertices are errors, and so is
/// ear clipping that would take more than 2^26 steps plus 8 per face corner of the file.
[[nodiscard]] std::string parse_obj(std::string_view text, ObjMesh& mesh);

/// The largest face parse_obj accepts.
inline constexpr std::size_t max_face_vertices = 65536;

}  // namespace rt
