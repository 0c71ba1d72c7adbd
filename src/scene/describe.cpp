// A readable summary of a loaded Scene: what `raylanes info SCENE` prints.
#include "scene/describe.h"

#include <algorithm>
#include <cstddef>
#include <sstream>
#include <string>

#include "geometry/primitives.h"

namespace rt {

namespace {

std::string format(float v) {
    std::ostringstream s;
    s << v;
    return s.str();
}

std::string format(const Float3& v) {
    std::ostringstream s;
    s << '(' << v.x << ", " << v.y << ", " << v.z << ')';
    return s.str();
}

std::string plural(std::size_t n, const std::string& noun) {
    return std::to_string(n) + " " + noun + (n == 1 ? "" : "s");
}

const char* name(MaterialType t) {
    switch (t) {
    case MaterialType::phong: return "phong";
    case MaterialType::mirror: return "mirror";
    case MaterialType::dielectric: return "dielectric";
    }
    return "?";
}

const char* name(Sampler s) {
    switch (s) {
    case Sampler::center: return "center";
    case Sampler::jittered: return "jittered";
    case Sampler::random: return "random";
    }
    return "?";
}

}  // namespace

SceneBounds scene_bounds(const Scene& scene) {
    const Box3 box = primitive_bounds(scene.primitives());
    if (box.empty()) return {};
    return {{box.lo[0], box.lo[1], box.lo[2]}, {box.hi[0], box.hi[1], box.hi[2]}, false};
}

void describe_scene(const Scene& scene, std::ostream& out) {
    const CameraSpec& c = scene.camera;
    const RenderSettings& r = scene.render;
    out << "scene:      " << scene.path << "\n";
    out << "camera:     eye " << format(c.eye) << ", look_at " << format(c.look_at) << ", up " << format(c.up)
        << ", fov_y " << format(c.fov_y) << " degrees, " << c.width << " x " << c.height << " pixels\n";
    out << "render:     " << plural(static_cast<std::size_t>(r.samples), "sample") << " per pixel (" << name(r.sampler)
        << "), max_depth " << r.max_depth << ", shading " << (r.shading == Shading::flat ? "flat" : "blinn-phong")
        << ", shadows " << (r.shadows ? "on" : "off") << ", tonemap " << (r.tonemap == Tonemap::srgb ? "srgb" : "clamp")
        << ", seed " << r.seed << ", min_weight " << format(r.min_weight) << "\n";
    out << "            background " << format(r.background) << ", ambient " << format(r.ambient) << "\n";

    std::size_t by_type[3] = {0, 0, 0};
    for (const Material& m : scene.materials) ++by_type[static_cast<std::size_t>(m.type)];
    std::size_t point = 0;
    for (const Light& l : scene.lights) point += l.type == LightType::point ? 1 : 0;
    out << "objects:    " << plural(scene.spheres.size(), "sphere") << ", " << plural(scene.triangles.size(), "triangle");
    if (scene.degenerate_triangles_skipped > 0)
        out << " (" << scene.degenerate_triangles_skipped << " degenerate mesh triangles skipped)";
    out << "\n";
    out << "materials:  " << scene.materials.size() << " (" << by_type[0] << " phong, " << by_type[1] << " mirror, "
        << by_type[2] << " dielectric)\n";
    out << "lights:     " << scene.lights.size() << " (" << point << " point, " << scene.lights.size() - point
        << " directional)\n";

    const SceneBounds b = scene_bounds(scene);
    if (b.empty)
        out << "bounds:     empty (no objects)\n";
    else
        out << "bounds:     min " << format(b.min) << ", max " << format(b.max) << "\n";

    for (const Material& m : scene.materials) {
        out << "material:   " << m.name << " (" << name(m.type) << ")";
        switch (m.type) {
        case MaterialType::phong:
            out << " ka " << format(m.ka) << " kd " << format(m.kd) << " ks " << format(m.ks) << " shininess "
                << format(m.shininess) << " km " << format(m.km);
            break;
        case MaterialType::mirror: out << " km " << format(m.km); break;
        case MaterialType::dielectric:
            out << " ior " << format(m.ior) << " fresnel "
                << (m.fresnel == Fresnel::constant ? "constant, reflectance " + format(m.reflectance) : std::string("schlick"))
                << " attenuation " << format(m.attenuation);
            break;
        }
        out << "\n";
    }
}

}  // namespace rt
