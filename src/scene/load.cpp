// Scene loading: JSON (with comments) -> validated Scene, or an rt::Error naming file:line:col (docs/scene-format.md).
#include "scene/load.h"

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string_view>
#include <unordered_map>
#include <utility>

#include "core/error.h"
#include "core/input_file.h"
#include "scene/append_triangle.h"
#include "scene/json_positions.h"
#include "scene/json_reader.h"
#include "scene/load_fast.h"
#include "scene/load_mesh.h"
#include "scene/name_suggestions.h"

namespace rt {

namespace {

constexpr std::int64_t int_max = std::numeric_limits<int>::max();

/// A string that must name one of `options`, as its enum value.
template <class Enum, std::size_t N>
Enum read_enum(const JsonReader& r, const JsonNode& node,
               const std::array<std::pair<std::string_view, Enum>, N>& options) {
    std::vector<std::string> names;
    for (const auto& option : options) names.emplace_back(option.first);
    return options[r.choice(node, names)].second;
}

constexpr std::array<std::pair<std::string_view, Sampler>, 3> samplers{
    {{"center", Sampler::center}, {"jittered", Sampler::jittered}, {"random", Sampler::random}}};
constexpr std::array<std::pair<std::string_view, Shading>, 2> shadings{
    {{"blinn-phong", Shading::blinn_phong}, {"flat", Shading::flat}}};
constexpr std::array<std::pair<std::string_view, Tonemap>, 2> tonemaps{
    {{"clamp", Tonemap::clamp}, {"srgb", Tonemap::srgb}}};
constexpr std::array<std::pair<std::string_view, MaterialType>, 3> material_types{
    {{"phong", MaterialType::phong}, {"mirror", MaterialType::mirror}, {"dielectric", MaterialType::dielectric}}};
constexpr std::array<std::pair<std::string_view, Fresnel>, 2> fresnels{
    {{"schlick", Fresnel::schlick}, {"constant", Fresnel::constant}}};
constexpr std::array<std::pair<std::string_view, LightType>, 4> light_types{
    {{"point", LightType::point}, {"directional", LightType::directional}, {"area", LightType::area},
     {"spot", LightType::spot}}};

enum class ObjectType : std::uint8_t { sphere, triangle, mesh, plane };
constexpr std::array<std::pair<std::string_view, ObjectType>, 4> object_types{
    {{"sphere", ObjectType::sphere}, {"triangle", ObjectType::triangle}, {"mesh", ObjectType::mesh},
     {"plane", ObjectType::plane}}};

bool is_zero(const Float3& v) { return v.x == 0.f && v.y == 0.f && v.z == 0.f; }

/// `v / |v|` in float, as a camera computes it; false when that is not a finite unit vector.
bool normalize_in_float(Float3& v) {
    const float length = std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
    if (!(length > 0.f) || !std::isfinite(length)) return false;
    v = {v.x / length, v.y / length, v.z / length};
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

/// The view must have a direction, and `up` must leave a right vector: the camera builds
/// forward = normalize(look_at - eye), right = normalize(cross(forward, up)).
void check_view(const JsonReader& r, const CameraSpec& c, const JsonNode& look_at, const JsonNode& up) {
    Float3 forward{c.look_at.x - c.eye.x, c.look_at.y - c.eye.y, c.look_at.z - c.eye.z};
    if (is_zero(forward))
        r.fail(look_at, "camera.look_at must differ from camera.eye (the view direction has zero length)");
    if (is_zero(c.up)) r.fail(up, "camera.up must not be zero-length");
    // Parallel: the sine of the angle between them, in double so that only the geometry counts.
    const double fx = forward.x, fy = forward.y, fz = forward.z, ux = c.up.x, uy = c.up.y, uz = c.up.z;
    const double sx = fy * uz - fz * uy, sy = fz * ux - fx * uz, sz = fx * uy - fy * ux;
    const double sine_squared = (sx * sx + sy * sy + sz * sz) / ((fx * fx + fy * fy + fz * fz) * (ux * ux + uy * uy + uz * uz));
    if (!(sine_squared > 1e-12))
        r.fail(up, "camera.up must not be parallel to the view direction (camera.look_at - camera.eye)");
    if (!normalize_in_float(forward))
        r.fail(look_at, "camera.look_at - camera.eye cannot be normalized in 32-bit floats (too long or too short)");
    Float3 right{forward.y * c.up.z - forward.z * c.up.y, forward.z * c.up.x - forward.x * c.up.z,
                 forward.x * c.up.y - forward.y * c.up.x};
    if (!normalize_in_float(right))
        r.fail(up, "camera.up cannot be normalized in 32-bit floats (too long or too short)");
}

CameraSpec read_camera(const JsonReader& r, const JsonNode& node) {
    r.check_keys(node, {"eye", "look_at", "up", "fov_y", "width", "height"}, {"aperture", "focus_distance"});
    CameraSpec c;
    const JsonNode look_at = r.member(node, "look_at"), up = r.member(node, "up");
    c.eye = r.float3(r.member(node, "eye"));
    c.look_at = r.float3(look_at);
    c.up = r.float3(up);
    const JsonNode fov_y = r.member(node, "fov_y");
    c.fov_y = r.number(fov_y);
    if (!(c.fov_y > 0.f && c.fov_y < 180.f)) r.fail_value(fov_y, "must be in (0, 180) degrees");
    const JsonNode height = r.member(node, "height");
    c.width = static_cast<int>(r.integer(r.member(node, "width"), 1, 65536));
    c.height = static_cast<int>(r.integer(height, 1, 65536));
    const std::int64_t pixels = std::int64_t{c.width} * c.height;
    if (pixels > (std::int64_t{1} << 28))
        r.fail(height, "camera.width x camera.height must be <= 268435456 (2^28), got " + std::to_string(c.width) +
                           " x " + std::to_string(c.height) + " = " + std::to_string(pixels));
    check_view(r, c, look_at, up);
    if (const auto aperture = r.find(node, "aperture")) c.aperture = r.non_negative(*aperture);
    if (const auto focus = r.find(node, "focus_distance")) {
        c.focus_distance = r.positive(*focus);
    } else {
        // |look_at - eye| in double, rounded once; check_view made sure it is a usable length.
        const double x = double(c.look_at.x) - c.eye.x, y = double(c.look_at.y) - c.eye.y, z = double(c.look_at.z) - c.eye.z;
        c.focus_distance = static_cast<float>(std::sqrt(x * x + y * y + z * z));
    }
    return c;
}

RenderSettings read_render(const JsonReader& r, const JsonNode& node) {
    r.check_keys(node, {"samples", "sampler", "max_depth", "background", "ambient", "shading"},
                 {"shadows", "tonemap", "seed", "min_weight", "max_rays_per_sample"});
    RenderSettings s;
    const JsonNode samples = r.member(node, "samples");
    s.samples = static_cast<int>(r.integer(samples, 1, 1 << 20));  // as --samples
    s.sampler = read_enum(r, r.member(node, "sampler"), samplers);
    if (s.sampler == Sampler::jittered) {
        const auto n = static_cast<int>(std::lround(std::sqrt(static_cast<double>(s.samples))));
        if (std::int64_t{n} * n != s.samples)
            r.fail_value(samples, "must be a perfect square (n x n strata) for sampler \"jittered\"");
    }
    // Capped like --max-depth: a ray's weight falls below any useful min_weight long before,
    // and the renderer keeps per-depth counters and queues.
    s.max_depth = static_cast<int>(r.integer(r.member(node, "max_depth"), 0, 1000));
    s.background = r.colour(r.member(node, "background"));
    s.ambient = r.colour(r.member(node, "ambient"));
    s.shading = read_enum(r, r.member(node, "shading"), shadings);
    if (const auto shadows = r.find(node, "shadows")) s.shadows = r.boolean(*shadows);
    if (const auto tonemap = r.find(node, "tonemap")) s.tonemap = read_enum(r, *tonemap, tonemaps);
    if (const auto seed = r.find(node, "seed"))
        s.seed = static_cast<std::uint32_t>(r.integer(*seed, 0, std::numeric_limits<std::uint32_t>::max()));
    if (const auto min_weight = r.find(node, "min_weight")) s.min_weight = r.non_negative(*min_weight);
    if (const auto max_rays = r.find(node, "max_rays_per_sample"))
        s.max_rays_per_sample = static_cast<std::uint64_t>(r.integer(*max_rays, 1, std::int64_t{1} << 53));
    return s;
}

/// A phong `kd` or `ka`: a colour [r, g, b], or {"checker": {"a": colour, "b": colour, "size": s > 0}},
/// whose colour a is returned and whose b and size go to `checker`.
Float3 read_textured_colour(const JsonReader& r, const JsonNode& node, Checker& checker) {
    if (!node.value->is_object()) {
        if (!node.value->is_array())
            r.fail_value(node, "must be a colour [r, g, b] or {\"checker\": {\"a\": ..., \"b\": ..., \"size\": ...}}");
        return r.colour(node);
    }
    r.check_keys(node, {"checker"}, {});
    const JsonNode spec = r.member(node, "checker");
    r.expect_object(spec);
    r.check_keys(spec, {"a", "b", "size"}, {});
    const Float3 a = r.colour(r.member(spec, "a"));
    checker.b = r.colour(r.member(spec, "b"));
    checker.size = r.positive(r.member(spec, "size"));
    return a;
}

Material read_material(const JsonReader& r, const std::string& name, const JsonNode& node) {
    Material m;
    m.name = name;
    r.expect_object(node);
    m.type = read_enum(r, r.member(node, "type"), material_types);
    switch (m.type) {
    case MaterialType::phong:
        r.check_keys(node, {"type", "ka", "kd", "ks", "shininess"}, {"km"});
        m.ka = read_textured_colour(r, r.member(node, "ka"), m.ka_checker);
        m.kd = read_textured_colour(r, r.member(node, "kd"), m.kd_checker);
        m.ks = r.colour(r.member(node, "ks"));
        m.shininess = r.non_negative(r.member(node, "shininess"));
        if (const auto km = r.find(node, "km")) m.km = r.colour(*km);
        break;
    case MaterialType::mirror:
        r.check_keys(node, {"type", "km"}, {});
        m.km = r.colour(r.member(node, "km"));
        break;
    case MaterialType::dielectric: {
        r.check_keys(node, {"type", "ior", "fresnel"}, {"attenuation", "reflectance"});
        m.ior = r.positive(r.member(node, "ior"));
        m.fresnel = read_enum(r, r.member(node, "fresnel"), fresnels);
        const auto reflectance = r.find(node, "reflectance");
        if (m.fresnel == Fresnel::constant) {
            if (!reflectance)
                r.fail(node, member_path(node.path, "reflectance") + ": missing required key (fresnel is \"constant\")");
            m.reflectance = r.number(*reflectance);
            if (!(m.reflectance >= 0.f && m.reflectance <= 1.f)) r.fail_value(*reflectance, "must be in [0, 1]");
        } else if (reflectance) {
            r.fail_at_key(*reflectance, reflectance->path + ": only allowed when fresnel is \"constant\"");
        }
        if (const auto attenuation = r.find(node, "attenuation")) m.attenuation = r.colour(*attenuation);
        break;
    }
    }
    return m;
}

/// A direction that must not be zero-length, normalized in double (so that tiny or huge
/// vectors still give a unit direction), rounded to float.
Float3 read_direction(const JsonReader& r, const JsonNode& direction) {
    const Float3 d = r.float3(direction);
    if (is_zero(d)) r.fail(direction, direction.path + " must not be zero-length");
    const double x = d.x, y = d.y, z = d.z, length = std::sqrt(x * x + y * y + z * z);
    return {static_cast<float>(x / length), static_cast<float>(y / length), static_cast<float>(z / length)};
}

/// The most samples an area light may take (as render.samples): each is a shadow ray per hit.
constexpr std::int64_t max_area_samples = std::int64_t{1} << 20;

/// An area light's rectangle and samples (docs/scene-format.md, "area").
void read_area_light(const JsonReader& r, const JsonNode& node, Light& l) {
    r.check_keys(node, {"type", "corner", "edge_u", "edge_v", "intensity", "samples"}, {});
    l.corner = r.float3(r.member(node, "corner"));
    const JsonNode edge_u = r.member(node, "edge_u"), edge_v = r.member(node, "edge_v");
    l.edge_u = r.float3(edge_u);
    l.edge_v = r.float3(edge_v);
    if (is_zero(l.edge_u)) r.fail(edge_u, edge_u.path + " must not be zero-length");
    if (is_zero(l.edge_v)) r.fail(edge_v, edge_v.path + " must not be zero-length");
    const JsonNode samples = r.member(node, "samples");
    l.samples = static_cast<int>(r.integer(samples, 1, max_area_samples));
    l.strata = static_cast<int>(std::lround(std::sqrt(static_cast<double>(l.samples))));
    if (l.strata * l.strata != l.samples)
        r.fail_value(samples, "must be a perfect square (strata x strata over the rectangle)");
}

/// A spot light's cone (docs/scene-format.md, "spot").
void read_spot_light(const JsonReader& r, const JsonNode& node, Light& l) {
    r.check_keys(node, {"type", "position", "direction", "angle", "intensity"}, {});
    l.position = r.float3(r.member(node, "position"));
    l.direction = read_direction(r, r.member(node, "direction"));
    const JsonNode angle = r.member(node, "angle");
    l.angle = r.number(angle);
    if (!(l.angle > 0.f && l.angle <= 180.f)) r.fail_value(angle, "must be in (0, 180] degrees (the cone's half-angle)");
    l.cos_angle = static_cast<float>(std::cos(double(l.angle) * (3.14159265358979323846 / 180.0)));
}

Light read_light(const JsonReader& r, const JsonNode& node) {
    Light l;
    r.expect_object(node);
    l.type = read_enum(r, r.member(node, "type"), light_types);
    switch (l.type) {
    case LightType::point:
        r.check_keys(node, {"type", "position", "intensity"}, {});
        l.position = r.float3(r.member(node, "position"));
        break;
    case LightType::directional:
        r.check_keys(node, {"type", "direction", "intensity"}, {});
        l.direction = read_direction(r, r.member(node, "direction"));
        break;
    case LightType::area: read_area_light(r, node, l); break;
    case LightType::spot: read_spot_light(r, node, l); break;
    }
    l.intensity = r.colour(r.member(node, "intensity"));
    return l;
}

/// Material names to their index in Scene::materials.
class MaterialNames {
public:
    explicit MaterialNames(const std::vector<Material>& materials) {
        for (std::size_t i = 0; i < materials.size(); ++i) {
            names_.push_back(materials[i].name);
            index_.emplace(materials[i].name, static_cast<std::uint32_t>(i));
        }
    }

    /// The index of the material that the string `node` names.
    [[nodiscard]] std::uint32_t index(const JsonReader& r, const JsonNode& node) const {
        const std::string name = r.string(node);
        const auto it = index_.find(name);
        if (it != index_.end()) return it->second;
        const std::string nearest = nearest_name(name, names_);
        const std::string hint = !nearest.empty() ? "did you mean " + quote_name(nearest) + "?"
                                 : names_.empty() ? "no materials are defined"
                                                  : "defined materials are " + quote_names(names_);
        r.fail(node, node.path + ": undefined material " + quote_name(name) + "; " + hint);
    }

private:
    std::vector<std::string> names_;
    std::unordered_map<std::string, std::uint32_t> index_;
};

void read_sphere(const JsonReader& r, const JsonNode& node, const MaterialNames& materials, Spheres& spheres) {
    r.check_keys(node, {"type", "center", "radius", "material"}, {});
    const Float3 center = r.float3(r.member(node, "center"));
    const float radius = r.positive(r.member(node, "radius"));
    const std::uint32_t material = materials.index(r, r.member(node, "material"));
    spheres.add(center.x, center.y, center.z, radius, material);
}

void read_triangle(const JsonReader& r, const JsonNode& node, const MaterialNames& materials, Triangles& triangles) {
    r.check_keys(node, {"type", "vertices", "material"}, {});
    const JsonNode vertices = r.member(node, "vertices");
    if (!vertices.value->is_array() || vertices.value->size() != 3)
        r.fail_value(vertices, "must be an array of 3 points");
    const Float3 a = r.float3(r.element(vertices, 0));
    const Float3 b = r.float3(r.element(vertices, 1));
    const Float3 c = r.float3(r.element(vertices, 2));
    const std::uint32_t material = materials.index(r, r.member(node, "material"));
    // A triangle written by hand with no area is a mistake, not something to skip silently.
    switch (append_triangle(triangles, a, b, c, material)) {
    case TriangleShape::ok: break;
    case TriangleShape::zero_area:
        r.fail(vertices, vertices.path + " form a degenerate triangle (zero area: the vertices are collinear or coincide)");
    case TriangleShape::not_finite:
        r.fail(vertices, vertices.path + " form a triangle whose normal is not finite in 32-bit floats (coordinates too large)");
    }
}

/// The most planes a scene may have: every ray tests every plane (they are outside the BVH).
constexpr std::size_t max_planes = 1024;

/// An infinite plane: a finite point on it and a non-zero normal, stored unit length
/// (docs/scene-format.md, "plane").
void read_plane(const JsonReader& r, const JsonNode& node, const MaterialNames& materials, Planes& planes) {
    r.check_keys(node, {"type", "point", "normal", "material"}, {});
    if (planes.size() == max_planes)
        r.fail(node, node.path + ": more than " + std::to_string(max_planes) +
                         " planes (every ray tests every plane; use triangles for finite pieces)");
    const Float3 point = r.float3(r.member(node, "point"));
    const Float3 normal = read_direction(r, r.member(node, "normal"));
    const std::uint32_t material = materials.index(r, r.member(node, "material"));
    planes.px.push_back(point.x);
    planes.py.push_back(point.y);
    planes.pz.push_back(point.z);
    planes.nx.push_back(normal.x);
    planes.ny.push_back(normal.y);
    planes.nz.push_back(normal.z);
    planes.material.push_back(material);
}

void read_objects(const JsonReader& r, const JsonNode& node, Scene& scene) {
    const MaterialNames materials(scene.materials);
    const std::size_t count = r.array_size(node);
    for (std::size_t i = 0; i < count; ++i) {
        const JsonNode object = r.element(node, i);
        r.expect_object(object);
        switch (read_enum(r, r.member(object, "type"), object_types)) {
        case ObjectType::sphere: read_sphere(r, object, materials, scene.spheres); break;
        case ObjectType::triangle: read_triangle(r, object, materials, scene.triangles); break;
        case ObjectType::plane: read_plane(r, object, materials, scene.planes); break;
        case ObjectType::mesh: {
            r.check_keys(object, {"type", "file", "material"}, {"scale", "rotate_y", "translate", "smooth"});
            const std::uint32_t material = materials.index(r, r.member(object, "material"));
            scene.degenerate_triangles_skipped +=
                append_mesh(r, object, material, scene.triangles, scene.shading_normals);
            break;
        }
        }
    }
}

}  // namespace

Scene parse_scene(const std::string& text, const std::string& path) {
    if (std::optional<Scene> fast = parse_scene_fast(text, path)) return std::move(*fast);  // big scenes; load_fast.h
    const JsonDocument doc(text, path);
    const JsonReader r(doc, path);
    const JsonNode root = r.root();
    if (!root.value->is_object()) r.fail(root, "the scene must be a JSON object, got " + JsonReader::describe(*root.value));
    r.check_keys(root, {"camera", "render", "materials", "objects"}, {"lights"});

    Scene scene;
    scene.path = path;
    scene.camera = read_camera(r, r.member(root, "camera"));
    scene.render = read_render(r, r.member(root, "render"));
    for (const auto& [name, material] : r.members(r.member(root, "materials")))
        scene.materials.push_back(read_material(r, name, material));
    if (const auto lights = r.find(root, "lights")) {
        const std::size_t count = r.array_size(*lights);
        for (std::size_t i = 0; i < count; ++i) scene.lights.push_back(read_light(r, r.element(*lights, i)));
    }
    read_objects(r, r.member(root, "objects"), scene);
    if (!scene.shading_normals.empty()) scene.shading_normals.resize(scene.triangles.size());
    return scene;
}

Scene load_scene_file(const std::string& path) {
    return parse_scene(read_input_file(path, "scene file"), path);
}

}  // namespace rt
