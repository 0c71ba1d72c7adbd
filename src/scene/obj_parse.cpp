// Wavefront OBJ text -> vertex positions and triangles, read strictly (docs/scene-format.md, mesh).
#include "scene/obj_parse.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <span>
#include <unordered_map>

#include "scene/exact_decimal.h"
#include "scene/obj_triangulate.h"

namespace rt {

namespace {

bool is_blank(char c) { return c == ' ' || c == '\t'; }
bool is_line_end(char c) { return c == '\n' || c == '\r'; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }

/// A token for a message: at most 40 characters, bytes outside printable ASCII as \xNN.
std::string shown(std::string_view token) {
    std::string out = "\"";
    for (std::size_t i = 0; i < token.size(); ++i) {
        if (i == 37 && token.size() > 40) {
            out += "...";
            break;
        }
        const auto c = static_cast<unsigned char>(token[i]);
        if (c == '"' || c == '\\') {
            out += '\\';
            out += static_cast<char>(c);
        } else if (c < 0x20 || c >= 0x7f) {
            char hex[8];
            std::snprintf(hex, sizeof hex, "\\x%02x", unsigned{c});
            out += hex;
        } else {
            out += static_cast<char>(c);
        }
    }
    return out + "\"";
}

/// The value of `token` if it is a finite decimal number, [+-] (digits [. digits*] | . digits)
/// [(e|E) [+-] digits], correctly rounded to double; "" or what is wrong with it.
const char* decimal_value(std::string_view token, double& value) {
    std::size_t i = 0;
    const std::size_t n = token.size();
    const bool negative = i < n && token[i] == '-';
    if (i < n && (token[i] == '+' || token[i] == '-')) ++i;
    std::uint64_t mantissa = 0;
    int digits = 0, exponent = 0;
    for (; i < n && is_digit(token[i]); ++i, ++digits) mantissa = 10 * mantissa + static_cast<unsigned>(token[i] - '0');
    if (i < n && token[i] == '.') {
        for (++i; i < n && is_digit(token[i]); ++i, ++digits, --exponent)
            mantissa = 10 * mantissa + static_cast<unsigned>(token[i] - '0');
    }
    if (digits == 0) return "is not a decimal number";
    bool short_exponent = true;
    if (i < n && (token[i] == 'e' || token[i] == 'E')) {
        ++i;
        const bool negative_exponent = i < n && token[i] == '-';
        if (i < n && (token[i] == '+' || token[i] == '-')) ++i;
        int e = 0, e_digits = 0;
        for (; i < n && is_digit(token[i]); ++i, ++e_digits)
            if (e_digits < 6) e = 10 * e + (token[i] - '0');
        if (e_digits == 0) return "is not a decimal number";
        short_exponent = e_digits < 6;
        exponent += negative_exponent ? -e : e;
    }
    if (i != n) return "is not a decimal number";
    if (short_exponent && exact_decimal(mantissa, digits, exponent, negative, value)) return "";
    const char* begin = token.data() + (token[0] == '+' ? 1 : 0);
    const char* end = token.data() + n;
    const auto [ptr, ec] = std::from_chars(begin, end, value, std::chars_format::general);
    if (ec == std::errc() && ptr == end) return std::isfinite(value) ? "" : "is out of range (not finite)";
    // Out of range: strtod tells overflow (infinity) from underflow (zero or a subnormal).
    const std::string copy(begin, end);
    value = std::strtod(copy.c_str(), nullptr);
    return std::isfinite(value) ? "" : "is out of range (not finite)";
}

/// A face corner `i`, `i/j`, `i//k` or `i/j/k` with non-zero integers: its vertex index i, as
/// written in `vertex_text`, and its normal index k (0 when the corner has none); false when
/// the corner is malformed.
bool parse_corner(std::string_view token, std::int64_t& vertex, std::string_view& vertex_text,
                  std::int64_t& normal) {
    normal = 0;
    // The common case first: digits only, short enough not to overflow.
    if (token.size() <= 18 && token[0] != '0') {
        std::int64_t v = 0;
        std::size_t k = 0;
        while (k < token.size() && is_digit(token[k])) v = 10 * v + (token[k++] - '0');
        if (k == token.size()) {
            vertex = v;
            vertex_text = token;
            return true;
        }
    }
    std::size_t parts = 0, i = 0;
    const std::size_t n = token.size();
    for (;;) {
        const std::size_t start = i;
        if (i < n && (token[i] == '-' || token[i] == '+')) ++i;
        const std::size_t digits_start = i;
        while (i < n && is_digit(token[i])) ++i;
        const bool empty = start == i;
        if (!empty) {
            if (digits_start == i) return false;  // a sign alone
            bool zero = true;
            for (std::size_t k = digits_start; k < i; ++k) zero = zero && token[k] == '0';
            if (zero) return false;
        }
        if (parts == 0) {
            if (empty) return false;
            vertex_text = token.substr(0, i);
            const char* b = token.data() + (token[0] == '+' ? 1 : 0);
            const auto [ptr, ec] = std::from_chars(b, token.data() + i, vertex);
            if (ec != std::errc()) vertex = token[0] == '-' ? std::numeric_limits<std::int64_t>::min()
                                                            : std::numeric_limits<std::int64_t>::max();
            (void)ptr;
        } else if (parts == 2 && !empty) {
            const char* b = token.data() + start + (token[start] == '+' ? 1 : 0);
            const auto [ptr, ec] = std::from_chars(b, token.data() + i, normal);
            if (ec != std::errc()) normal = token[start] == '-' ? std::numeric_limits<std::int64_t>::min()
                                                                : std::numeric_limits<std::int64_t>::max();
            (void)ptr;
        } else if (empty && !(parts == 1 && i < n && token[i] == '/')) {
            return false;  // only the texture index of i//k may be left out
        }
        ++parts;
        if (i == n) return true;
        if (token[i] != '/' || parts == 3) return false;
        ++i;
        if (i == n) return false;
    }
}

/// Line-by-line reader over the text.
class Lines {
public:
    explicit Lines(std::string_view text) : text_(text) {}

    /// Starts the next line; false at the end of the text.
    bool next() {
        if (pos_ >= text_.size()) return false;
        ++number_;
        return true;
    }
    /// Skips blanks; then the next token (up to a blank, line end or `#`), empty at the line's
    /// end. Sets `nul` when it meets a NUL byte.
    std::string_view token() {
        while (pos_ < text_.size() && is_blank(text_[pos_])) ++pos_;
        const std::size_t start = pos_;
        while (pos_ < text_.size()) {
            const char c = text_[pos_];
            if (c == '\0') nul = true;
            if (is_blank(c) || is_line_end(c) || c == '#' || c == '\0') break;
            ++pos_;
        }
        return text_.substr(start, pos_ - start);
    }
    /// Whether the rest of the line is a comment or nothing; false at a NUL byte, which sets `nul`.
    [[nodiscard]] bool at_line_end() {
        while (pos_ < text_.size() && is_blank(text_[pos_])) ++pos_;
        if (pos_ < text_.size() && text_[pos_] == '\0') nul = true;
        return pos_ >= text_.size() || is_line_end(text_[pos_]) || text_[pos_] == '#';
    }
    /// Moves past the end of the line (a NUL byte on the way sets `nul` and stops there).
    void finish() {
        while (pos_ < text_.size() && !is_line_end(text_[pos_])) {
            if (text_[pos_] == '\0') {
                nul = true;
                return;
            }
            ++pos_;
        }
        if (pos_ < text_.size() && text_[pos_] == '\r' && pos_ + 1 < text_.size() && text_[pos_ + 1] == '\n') ++pos_;
        ++pos_;
    }
    [[nodiscard]] std::size_t number() const { return number_; }

    bool nul = false;

private:
    std::string_view text_;
    std::size_t pos_ = 0;
    std::size_t number_ = 0;
};

std::string at_line(std::size_t line, const std::string& what) { return "line " + std::to_string(line) + ": " + what; }

const char* const nul_message = "a NUL byte: this is not a text OBJ file";

/// The numbers of a `v`, `vn` or `vt` line, at most 7; "" or what is wrong.
std::string read_numbers(Lines& lines, std::string_view command, double* values, std::size_t& count) {
    count = 0;
    for (std::string_view token = lines.token(); !token.empty(); token = lines.token()) {
        if (lines.nul) break;
        if (count == 7) return std::string(command) + " has more than 7 numbers";
        const std::string_view wrong = decimal_value(token, values[count]);
        if (!wrong.empty()) return std::string(command) + ": " + shown(token) + " " + std::string(wrong);
        ++count;
    }
    if (lines.nul || !lines.at_line_end()) {
        if (lines.nul) return nul_message;
        return std::string(command) + ": " + shown(lines.token()) + " is not a decimal number";
    }
    return "";
}

/// The normal index of each corner of `mesh` from `emitted` on (the triangles of `face`, whose
/// corner k has normal `normals[k]`): triangulation emits vertex indices, so a polygon's corner
/// is found by its vertex (the first corner with that vertex, if a polygon repeats one).
void append_corner_normals(std::span<const std::uint32_t> face, const std::uint32_t* normals, ObjMesh& mesh,
                           std::size_t emitted) {
    mesh.corner_normals.resize(emitted, ObjMesh::no_normal);
    if (face.size() == 3) {
        mesh.corner_normals.insert(mesh.corner_normals.end(), normals, normals + 3);
        return;
    }
    std::unordered_map<std::uint32_t, std::uint32_t> by_vertex;
    for (std::size_t k = face.size(); k-- > 0;) by_vertex[face[k]] = normals[k];
    for (std::size_t c = emitted; c < mesh.corners.size(); ++c) mesh.corner_normals.push_back(by_vertex[mesh.corners[c]]);
}

}  // namespace

std::string parse_obj(std::string_view text, ObjMesh& mesh) {
    mesh = ObjMesh{};
    // Faces as parsed: their vertex indices (negative ones already resolved; positive ones
    // checked against the final count), where each ends, and its line.
    std::vector<std::uint32_t> face_corners, face_end;
    std::vector<std::uint32_t> face_line;
    std::size_t bad_line = 0;      // the first line with a negative index out of range
    std::string bad_index;         // that index, as written
    std::int64_t max_positive = 0; // the largest positive vertex index
    std::vector<std::uint32_t> corner_scratch;
    std::vector<std::uint32_t> face_normals;  // per face corner: its normal index or no_normal
    std::int64_t max_normal = 0;               // the largest positive normal index
    bool any_normal = false;
    Lines lines(text);
    double values[7];
    while (lines.next()) {
        const std::size_t line = lines.number();
        const std::string_view command = lines.token();
        if (lines.nul) return at_line(line, nul_message);
        if (command == "v" || command == "vn" || command == "vt") {
            std::size_t count = 0;
            const std::string error = read_numbers(lines, command, values, count);
            if (!error.empty()) return at_line(line, error);
            if (command == "v") {
                if (count != 3 && count != 4 && count != 6)
                    return at_line(line, "v needs x y z (then w, or r g b), got " + std::to_string(count) +
                                             (count == 1 ? " number" : " numbers"));
                for (int k = 0; k < 3; ++k) mesh.positions.push_back(static_cast<float>(values[k]));
            } else if (command == "vn") {
                if (count != 3) return at_line(line, "vn needs x y z, got " + std::to_string(count) +
                                                         (count == 1 ? " number" : " numbers"));
                for (int k = 0; k < 3; ++k) mesh.normals.push_back(static_cast<float>(values[k]));
            } else {
                if (count < 1 || count > 3)
                    return at_line(line, "vt needs u [v [w]], got " + std::to_string(count) + " numbers");
            }
        } else if (command == "f") {
            const std::size_t vertices_so_far = mesh.vertex_count();
            std::size_t n = 0;
            for (std::string_view token = lines.token(); !token.empty(); token = lines.token()) {
                if (lines.nul) break;
                std::int64_t index = 0, normal = 0;
                std::string_view index_text;
                if (!parse_corner(token, index, index_text, normal))
                    return at_line(line, "face corner " + shown(token) +
                                             " is not i, i/j, i//k or i/j/k with non-zero integer indices");
                if (++n > max_face_vertices)
                    return at_line(line, "a face of more than " + std::to_string(max_face_vertices) + " vertices");
                std::uint32_t resolved = 0;
                if (index > 0) {
                    if (index > max_positive) max_positive = index;
                    resolved = index > std::numeric_limits<std::uint32_t>::max()
                                   ? std::numeric_limits<std::uint32_t>::max()
                                   : static_cast<std::uint32_t>(index - 1);
                } else if (index >= -static_cast<std::int64_t>(vertices_so_far)) {
                    resolved = static_cast<std::uint32_t>(static_cast<std::int64_t>(vertices_so_far) + index);
                } else if (bad_line == 0) {
                    bad_line = line;
                    bad_index = std::string(index_text);
                }
                face_corners.push_back(resolved);
                std::uint32_t normal_index = ObjMesh::no_normal;
                if (normal > 0) {
                    if (normal > max_normal) max_normal = normal;
                    normal_index = normal > std::int64_t{ObjMesh::no_normal} ? ObjMesh::no_normal - 1
                                                                             : static_cast<std::uint32_t>(normal - 1);
                } else if (normal < 0) {
                    const auto normals_so_far = static_cast<std::int64_t>(mesh.normals.size() / 3);
                    if (normal >= -normals_so_far) normal_index = static_cast<std::uint32_t>(normals_so_far + normal);
                }
                any_normal = any_normal || normal != 0;
                face_normals.push_back(normal_index);
            }
            if (lines.nul) return at_line(line, nul_message);
            if (!lines.at_line_end()) {
                if (lines.nul) return at_line(line, nul_message);
                return at_line(line, "face corner " + shown(lines.token()) + " is not i, i/j, i//k or i/j/k");
            }
            // 32-bit indices: more than 4 billion corners or vertices needs a file of many GiB.
            if (face_corners.size() >= std::numeric_limits<std::uint32_t>::max() ||
                mesh.vertex_count() >= std::numeric_limits<std::uint32_t>::max())
                return at_line(line, "more than 4294967295 face corners or vertices");
            face_end.push_back(static_cast<std::uint32_t>(face_corners.size()));
            face_line.push_back(static_cast<std::uint32_t>(std::min<std::size_t>(line, std::numeric_limits<std::uint32_t>::max())));
        }
        lines.finish();  // any other command, a comment or an empty line
        if (lines.nul) return at_line(line, nul_message);
    }

    // Positive indices may point ahead; now that every vertex is known, find the first line
    // with an index out of range (either kind).
    const std::size_t vertex_count = mesh.vertex_count();
    const auto describe_count = [&] {
        return "(the file has " + std::to_string(vertex_count) + (vertex_count == 1 ? " vertex)" : " vertices)");
    };
    if (max_positive > static_cast<std::int64_t>(vertex_count)) {
        std::size_t begin = 0;
        for (std::size_t f = 0; f < face_end.size(); ++f) {
            if (bad_line != 0 && face_line[f] >= bad_line) break;
            for (std::size_t k = begin; k < face_end[f]; ++k) {
                if (face_corners[k] >= vertex_count) {
                    // Read the line again for the index as written.
                    Lines again(text);
                    while (again.next() && again.number() < face_line[f]) again.finish();
                    (void)again.token();
                    std::int64_t index = 0, normal = 0;
                    std::string_view index_text;
                    for (std::string_view token = again.token(); !token.empty(); token = again.token())
                        if (parse_corner(token, index, index_text, normal) && index > static_cast<std::int64_t>(vertex_count))
                            break;
                    return at_line(face_line[f], "face vertex index " + std::string(index_text) + " is out of range " +
                                                     describe_count());
                }
            }
            begin = face_end[f];
        }
    }
    if (bad_line != 0) return at_line(bad_line, "face vertex index " + bad_index + " is out of range " + describe_count());

    // A normal index past the file's normals leaves its corner without one (the triangle shades
    // flat): normals are optional shading data, and files that name missing ones load as before.
    const std::size_t normal_count = mesh.normals.size() / 3;
    if (max_normal > static_cast<std::int64_t>(normal_count))
        for (std::uint32_t& k : face_normals)
            if (k != ObjMesh::no_normal && k >= normal_count) k = ObjMesh::no_normal;

    // Triangulate in file order; the budget bounds ear clipping on hostile polygons.
    std::uint64_t budget = (std::uint64_t{1} << 26) + 8 * std::uint64_t{face_corners.size()};
    mesh.corners.reserve(3 * face_end.size());
    std::size_t begin = 0;
    for (std::size_t f = 0; f < face_end.size(); ++f) {
        const std::span<const std::uint32_t> face(face_corners.data() + begin, face_end[f] - begin);
        begin = face_end[f];
        if (face.size() < 3) {
            ++mesh.short_faces;
            continue;
        }
        mesh.polygon_triangles += face.size() - 2;
        const std::size_t emitted = mesh.corners.size();
        if (face.size() == 3) {
            mesh.corners.insert(mesh.corners.end(), face.begin(), face.end());
        } else if (!triangulate_polygon(face, mesh.positions, mesh.corners, budget)) {
            return at_line(face_line[f], "too many polygon vertices to triangulate in bounded time");
        }
        if (any_normal) append_corner_normals(face, &face_normals[face_end[f] - face.size()], mesh, emitted);
    }
    if (any_normal) mesh.corner_normals.resize(mesh.corners.size(), ObjMesh::no_normal);
    return "";
}

}  // namespace rt
