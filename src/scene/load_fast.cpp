// The fast path for big scenes: plain sphere and triangle objects read in one pass, everything else left to the exact reader (load.h).
#include "scene/load_fast.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "core/error.h"
#include "scene/append_triangle.h"
#include "scene/exact_decimal.h"
#include "scene/load.h"

namespace rt {

namespace {

/// The smallest magnitude that rounds to infinity as a float (as in json_reader.cpp).
constexpr double float_overflow = 0x1.ffffffp127;

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }

/// Thrown inside the fast path when it must leave the text to parse_scene.
struct Decline {};

/// A cursor over NUL-terminated text (a std::string's); every method declines on anything it
/// does not expect. The terminating NUL is never accepted, so nothing reads past it.
class Cursor {
public:
    explicit Cursor(const std::string& text) : begin_(text.c_str()), p_(begin_), end_(begin_ + text.size()) {}

    [[nodiscard]] std::size_t offset() const { return static_cast<std::size_t>(p_ - begin_); }
    [[nodiscard]] bool at_end() const { return p_ == end_; }
    [[nodiscard]] char peek() const { return *p_; }

    /// Skips JSON whitespace only.
    void skip_space() {
        while (is_space(*p_)) ++p_;
    }
    /// Skips whitespace and comments (`//` to a \n with no \r before it, `/* */`).
    void skip_space_and_comments() {
        for (;;) {
            skip_space();
            if (*p_ != '/') return;
            const std::string_view rest(p_, static_cast<std::size_t>(end_ - p_));
            if (p_[1] == '/') {
                const std::size_t end = rest.find('\n');
                if (end == std::string_view::npos || rest.substr(0, end).find('\r') != std::string_view::npos)
                    throw Decline{};
                p_ += end + 1;
            } else if (p_[1] == '*') {
                const std::size_t end = rest.find("*/", 2);
                if (end == std::string_view::npos) throw Decline{};
                p_ += end + 2;
            } else {
                throw Decline{};
            }
        }
    }
    void expect(char c) {
        if (*p_ != c) throw Decline{};
        ++p_;
    }
    /// A string of printable ASCII without escapes; returns its contents.
    std::string_view plain_string() {
        expect('"');
        const char* start = p_;
        for (char c = *p_; c != '"'; c = *++p_)
            if (c < 0x20 || c > 0x7e || c == '\\') throw Decline{};
        return {start, static_cast<std::size_t>(p_++ - start)};
    }
    /// Skips a string of ASCII (escapes allowed: parse_scene checks them).
    void skip_string() {
        expect('"');
        for (;;) {
            const char c = *p_;
            if (c < 0x20 || c > 0x7e) throw Decline{};
            ++p_;
            if (c == '"') return;
            if (c == '\\') {
                if (*p_ < 0x20) throw Decline{};
                ++p_;
            }
        }
    }
    /// Skips one value of any kind; its well-formedness is parse_scene's to judge.
    void skip_value() {
        int depth = 0;
        do {
            skip_space_and_comments();
            const char c = *p_;
            if (c == '"') {
                skip_string();
            } else if (c == '{' || c == '[') {
                ++depth;
                ++p_;
            } else if (c == '}' || c == ']') {
                if (--depth < 0) throw Decline{};
                ++p_;
            } else if (c == ',' || c == ':') {
                if (depth == 0) throw Decline{};
                ++p_;
            } else {
                const char* start = p_;
                for (char d = *p_; !(is_space(d) || d == ',' || d == ':' || d == '[' || d == ']' || d == '{' ||
                                     d == '}' || d == '"' || d == '/');
                     d = *++p_)
                    if (d < 0x20 || d > 0x7e) throw Decline{};
                if (p_ == start) throw Decline{};
            }
        } while (depth > 0);
    }
    /// A JSON number, as nlohmann reads it (correctly rounded to double) and JsonReader::number()
    /// takes it: finite as a 32-bit float, rounded to float.
    float number() {
        const char* start = p_;
        const bool negative = *p_ == '-';
        p_ += negative;
        std::uint64_t mantissa = 0;
        int digits = 0, exponent = 0;
        bool integer = true;
        if (*p_ == '0') {
            ++p_;
        } else if (is_digit(*p_)) {
            for (; is_digit(*p_); ++p_, ++digits) mantissa = 10 * mantissa + static_cast<unsigned>(*p_ - '0');
        } else {
            throw Decline{};
        }
        if (*p_ == '.') {
            integer = false;
            ++p_;
            if (!is_digit(*p_)) throw Decline{};
            for (; is_digit(*p_); ++p_, ++digits, --exponent) mantissa = 10 * mantissa + static_cast<unsigned>(*p_ - '0');
        }
        bool short_exponent = true;
        if (*p_ == 'e' || *p_ == 'E') {
            integer = false;
            ++p_;
            const bool negative_exponent = *p_ == '-';
            if (*p_ == '+' || *p_ == '-') ++p_;
            if (!is_digit(*p_)) throw Decline{};
            int e = 0, e_digits = 0;
            for (; is_digit(*p_); ++p_, ++e_digits)
                if (e_digits < 6) e = 10 * e + (*p_ - '0');
            short_exponent = e_digits < 6;
            exponent += negative_exponent ? -e : e;
        }
        double value = 0.0;
        if (!short_exponent || !exact_decimal(mantissa, digits, exponent, negative, value)) {
            const auto [end, ec] = std::from_chars(start, p_, value);
            if (ec != std::errc() || end != p_) throw Decline{};
        }
        // nlohmann stores an integer as an integer: -0 is 0, not negative zero.
        if (integer && value == 0.0) value = 0.0;
        if (!(std::fabs(value) < float_overflow)) throw Decline{};
        return static_cast<float>(value);
    }
    Float3 float3() {
        expect('[');
        skip_space();
        const float x = number();
        skip_space();
        expect(',');
        skip_space();
        const float y = number();
        skip_space();
        expect(',');
        skip_space();
        const float z = number();
        skip_space();
        expect(']');
        return {x, y, z};
    }

private:
    const char* begin_;
    const char* p_;
    const char* end_;
};

/// The objects read, with their materials by name until the materials are known: each object
/// holds an index into `names`, the distinct names in order of first use.
struct FastObjects {
    Spheres spheres;
    Triangles triangles;
    std::vector<std::string_view> names;
    std::uint32_t last = 0;  ///< the index of the name used last (objects run in materials)

    /// Room for every object that `bytes` of text can hold, so the arrays never move while they
    /// grow (the pages beyond what is used are never touched).
    void reserve(std::size_t bytes) {
        const std::size_t spheres_max = bytes / 59 + 1;    // {"type":"sphere","center":[0,0,0],"radius":1,"material":""}
        const std::size_t triangles_max = bytes / 70 + 1;  // the same for a triangle
        for (auto* v : {&spheres.cx, &spheres.cy, &spheres.cz, &spheres.radius, &spheres.radius2}) v->reserve(spheres_max);
        spheres.material.reserve(spheres_max);
        for (auto* v : {&triangles.ax, &triangles.ay, &triangles.az, &triangles.bx, &triangles.by, &triangles.bz,
                        &triangles.cx, &triangles.cy, &triangles.cz, &triangles.nx, &triangles.ny, &triangles.nz})
            v->reserve(triangles_max);
        triangles.material.reserve(triangles_max);
    }
    /// The index in `names` of `name`, added if new.
    std::uint32_t name_index(std::string_view name) {
        if (!names.empty() && names[last] == name) return last;
        for (std::uint32_t i = 0; i < names.size(); ++i)
            if (names[i] == name) return last = i;
        if (names.size() >= 4096) throw Decline{};  // a linear search is no longer cheap
        names.push_back(name);
        return last = static_cast<std::uint32_t>(names.size() - 1);
    }
};

/// One object of the array: a sphere or a triangle with exactly its keys.
void read_object(Cursor& in, FastObjects& out) {
    enum Key : unsigned { type = 1, center = 2, radius = 4, material = 8, vertices = 16 };
    unsigned seen = 0;
    bool sphere = false;
    Float3 c, v[3];
    float r = 0.f;
    std::string_view material_name;
    in.expect('{');
    in.skip_space();
    if (in.peek() == '}') throw Decline{};
    for (;;) {
        const std::string_view key = in.plain_string();
        in.skip_space();
        in.expect(':');
        in.skip_space();
        unsigned bit = 0;
        if (key == "type") {
            const std::string_view t = in.plain_string();
            if (t == "sphere") sphere = true;
            else if (t != "triangle") throw Decline{};
            bit = type;
        } else if (key == "center") {
            c = in.float3();
            bit = center;
        } else if (key == "radius") {
            r = in.number();
            bit = radius;
        } else if (key == "material") {
            material_name = in.plain_string();
            bit = material;
        } else if (key == "vertices") {
            in.expect('[');
            for (int k = 0; k < 3; ++k) {
                in.skip_space();
                if (k > 0) {
                    in.expect(',');
                    in.skip_space();
                }
                v[k] = in.float3();
            }
            in.skip_space();
            in.expect(']');
            bit = vertices;
        } else {
            throw Decline{};
        }
        if (seen & bit) throw Decline{};  // a duplicate key: parse_scene reports it
        seen |= bit;
        in.skip_space();
        if (in.peek() == '}') break;
        in.expect(',');
        in.skip_space();
    }
    in.expect('}');
    if (sphere) {
        if (seen != (type | center | radius | material) || !(r > 0.f)) throw Decline{};
        out.spheres.add(c.x, c.y, c.z, r, out.name_index(material_name));
    } else {
        if (seen != (type | vertices | material)) throw Decline{};
        if (append_triangle(out.triangles, v[0], v[1], v[2], out.name_index(material_name)) != TriangleShape::ok)
            throw Decline{};
    }
}

/// The `objects` array; declines when it is empty.
void read_objects(Cursor& in, FastObjects& out) {
    in.expect('[');
    in.skip_space();
    if (in.peek() == ']') throw Decline{};
    for (;;) {
        read_object(in, out);
        in.skip_space();
        if (in.peek() == ']') break;
        in.expect(',');
        in.skip_space();
    }
    in.expect(']');
}

/// Each object's index into `names` replaced by its material's index in `materials`, as
/// parse_scene's MaterialNames finds it; declines on an undefined name.
void resolve(const std::vector<std::string_view>& names, const std::vector<Material>& materials,
             std::vector<std::uint32_t>& indices) {
    std::vector<std::uint32_t> to_material(names.size());
    for (std::size_t n = 0; n < names.size(); ++n) {
        std::size_t m = 0;
        while (m < materials.size() && materials[m].name != names[n]) ++m;
        if (m == materials.size()) throw Decline{};
        to_material[n] = static_cast<std::uint32_t>(m);
    }
    for (std::uint32_t& index : indices) index = to_material[index];
}

}  // namespace

std::optional<Scene> parse_scene_fast(const std::string& text, const std::string& path) try {
    Cursor in(text);
    in.skip_space_and_comments();
    in.expect('{');
    std::size_t objects_begin = 0, objects_end = 0;
    FastObjects objects;
    in.skip_space_and_comments();
    if (in.peek() != '}') {
        for (;;) {
            const std::string_view key = in.plain_string();
            in.skip_space_and_comments();
            in.expect(':');
            in.skip_space_and_comments();
            if (key == "objects") {
                if (objects_end != 0) throw Decline{};  // given twice
                objects_begin = in.offset();
                objects.reserve(text.size() - objects_begin);
                read_objects(in, objects);
                objects_end = in.offset();
            } else {
                in.skip_value();
            }
            in.skip_space_and_comments();
            if (in.peek() == '}') break;
            in.expect(',');
            in.skip_space_and_comments();
        }
    }
    in.expect('}');
    in.skip_space_and_comments();
    if (!in.at_end() || objects_end == 0) throw Decline{};

    // Everything but the objects, read and checked by parse_scene.
    const std::string_view all(text);
    std::string rest;
    rest.reserve(text.size() - (objects_end - objects_begin) + 2);
    rest.append(all.substr(0, objects_begin)).append("[]").append(all.substr(objects_end));
    Scene scene;
    try {
        scene = parse_scene(rest, path);
    } catch (const Error&) {
        return std::nullopt;
    }
    if (!scene.spheres.material.empty() || !scene.triangles.material.empty()) return std::nullopt;

    resolve(objects.names, scene.materials, objects.spheres.material);
    resolve(objects.names, scene.materials, objects.triangles.material);
    scene.spheres = std::move(objects.spheres);
    scene.triangles = std::move(objects.triangles);
    return scene;
} catch (const Decline&) {
    return std::nullopt;
}

}  // namespace rt
