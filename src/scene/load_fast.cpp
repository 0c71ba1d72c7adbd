// The fast path for big scenes: plain sphere and triangle objects read in one pass, everything else left to the exact reader (load.h).
#include "scene/load_fast.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/error.h"
#include "scene/append_triangle.h"
#include "scene/load.h"

namespace rt {

namespace {

/// The smallest magnitude that rounds to infinity as a float (as in json_reader.cpp).
constexpr double float_overflow = 0x1.ffffffp127;

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }

/// Thrown inside the fast path when it must leave the text to parse_scene.
struct Decline {};

/// A cursor over the text; every method declines on anything it does not expect.
class Cursor {
public:
    explicit Cursor(std::string_view text) : text_(text) {}

    [[nodiscard]] std::size_t offset() const { return i_; }
    [[nodiscard]] bool at_end() const { return i_ >= text_.size(); }
    [[nodiscard]] char peek() const { return i_ < text_.size() ? text_[i_] : '\0'; }

    /// Skips JSON whitespace only.
    void skip_space() {
        while (i_ < text_.size() && is_space(text_[i_])) ++i_;
    }
    /// Skips whitespace and comments (`//` to a \n with no \r before it, `/* */`).
    void skip_space_and_comments() {
        for (;;) {
            skip_space();
            if (peek() != '/') return;
            if (i_ + 1 >= text_.size()) throw Decline{};
            if (text_[i_ + 1] == '/') {
                const std::size_t end = text_.find('\n', i_);
                if (end == std::string_view::npos || text_.substr(i_, end - i_).find('\r') != std::string_view::npos)
                    throw Decline{};
                i_ = end + 1;
            } else if (text_[i_ + 1] == '*') {
                const std::size_t end = text_.find("*/", i_ + 2);
                if (end == std::string_view::npos) throw Decline{};
                i_ = end + 2;
            } else {
                throw Decline{};
            }
        }
    }
    void expect(char c) {
        if (peek() != c) throw Decline{};
        ++i_;
    }
    /// A string of printable ASCII without escapes; returns its contents.
    std::string_view plain_string() {
        expect('"');
        const std::size_t start = i_;
        for (;;) {
            if (i_ >= text_.size()) throw Decline{};
            const char c = text_[i_];
            if (c == '"') break;
            if (c < 0x20 || c > 0x7e || c == '\\') throw Decline{};
            ++i_;
        }
        return text_.substr(start, i_++ - start);
    }
    /// Skips a string of ASCII (escapes allowed: parse_scene checks them).
    void skip_string() {
        expect('"');
        for (;;) {
            if (i_ >= text_.size()) throw Decline{};
            const char c = text_[i_++];
            if (c == '"') return;
            if (c < 0x20 || c > 0x7e) throw Decline{};
            if (c == '\\') ++i_;
        }
    }
    /// Skips one value of any kind; its well-formedness is parse_scene's to judge.
    void skip_value() {
        int depth = 0;
        do {
            skip_space_and_comments();
            const char c = peek();
            if (c == '"') {
                skip_string();
            } else if (c == '{' || c == '[') {
                ++depth;
                ++i_;
            } else if (c == '}' || c == ']') {
                if (--depth < 0) throw Decline{};
                ++i_;
            } else if (c == ',' || c == ':') {
                if (depth == 0) throw Decline{};
                ++i_;
            } else {
                const std::size_t start = i_;
                while (i_ < text_.size()) {
                    const char d = text_[i_];
                    if (is_space(d) || d == ',' || d == ':' || d == '[' || d == ']' || d == '{' || d == '}' ||
                        d == '"' || d == '/')
                        break;
                    if (d < 0x20 || d > 0x7e) throw Decline{};
                    ++i_;
                }
                if (i_ == start) throw Decline{};
            }
        } while (depth > 0);
    }
    /// A JSON number, as nlohmann reads it and JsonReader::number() takes it: finite as a
    /// 32-bit float, rounded to float.
    float number() {
        const std::size_t start = i_;
        bool integer = true;
        if (peek() == '-') ++i_;
        if (peek() == '0') {
            ++i_;
        } else if (is_digit(peek())) {
            while (is_digit(peek())) ++i_;
        } else {
            throw Decline{};
        }
        if (peek() == '.') {
            integer = false;
            ++i_;
            if (!is_digit(peek())) throw Decline{};
            while (is_digit(peek())) ++i_;
        }
        if (peek() == 'e' || peek() == 'E') {
            integer = false;
            ++i_;
            if (peek() == '+' || peek() == '-') ++i_;
            if (!is_digit(peek())) throw Decline{};
            while (is_digit(peek())) ++i_;
        }
        double value = 0.0;
        const auto [end, ec] = std::from_chars(text_.data() + start, text_.data() + i_, value);
        if (ec != std::errc() || end != text_.data() + i_) throw Decline{};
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
    std::string_view text_;
    std::size_t i_ = 0;
};

/// The objects read, with their materials by name until the materials are known.
struct FastObjects {
    Spheres spheres;
    Triangles triangles;
    std::vector<std::string_view> sphere_materials, triangle_materials;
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
        out.spheres.cx.push_back(c.x);
        out.spheres.cy.push_back(c.y);
        out.spheres.cz.push_back(c.z);
        out.spheres.radius.push_back(r);
        out.sphere_materials.push_back(material_name);
    } else {
        if (seen != (type | vertices | material)) throw Decline{};
        if (append_triangle(out.triangles, v[0], v[1], v[2], 0) != TriangleShape::ok) throw Decline{};
        out.triangle_materials.push_back(material_name);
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

/// Material names to indices, as parse_scene's MaterialNames; declines on an undefined name.
void resolve(const std::vector<std::string_view>& names, const std::unordered_map<std::string_view, std::uint32_t>& index,
             std::vector<std::uint32_t>& materials) {
    materials.resize(names.size());
    std::string_view last;
    std::uint32_t last_index = 0;
    for (std::size_t i = 0; i < names.size(); ++i) {
        if (i == 0 || names[i] != last) {
            const auto it = index.find(names[i]);
            if (it == index.end()) throw Decline{};
            last = names[i];
            last_index = it->second;
        }
        materials[i] = last_index;
    }
}

}  // namespace

std::optional<Scene> parse_scene_fast(std::string_view text, const std::string& path) try {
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
    std::string rest;
    rest.reserve(text.size() - (objects_end - objects_begin) + 2);
    rest.append(text.substr(0, objects_begin)).append("[]").append(text.substr(objects_end));
    Scene scene;
    try {
        scene = parse_scene(rest, path);
    } catch (const Error&) {
        return std::nullopt;
    }
    if (!scene.spheres.material.empty() || !scene.triangles.material.empty()) return std::nullopt;

    std::unordered_map<std::string_view, std::uint32_t> index;
    for (std::size_t i = 0; i < scene.materials.size(); ++i)
        index.emplace(scene.materials[i].name, static_cast<std::uint32_t>(i));
    resolve(objects.sphere_materials, index, objects.spheres.material);
    resolve(objects.triangle_materials, index, objects.triangles.material);
    scene.spheres = std::move(objects.spheres);
    scene.triangles = std::move(objects.triangles);
    return scene;
} catch (const Decline&) {
    return std::nullopt;
}

}  // namespace rt
