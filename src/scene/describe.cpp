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
    if (c.aperture > 0.f)
        out << "            depth of field: aperture " << format(c.aperture) << ", focus_distance " << format(c.focus_distance)
            << "\n";
    out << "render:     " << plural(static_cast<std::size_t>(r.samples), "sample") << " per pixel (" << name(r.sampler)
        << "), max_depth " << r.max_depth << ", shading " << (r.shading == Shading::flat ? "flat" : "blinn-phong")
        << ", shadows " << (r.shadows ? "on" : "off") << ", tonemap " << (r.tonemap == Tonemap::srgb ? "srgb" : "clamp")
        << ", seed " << r.seed << ", min_weight " << format(r.min_weight) << "\n";
    out << "            background " << format(r.background) << ", ambient " << format(r.ambient) << "\n";

    std::size_t by_type[3] = {0, 0, 0};
    for (const Material& m : scene.materials) ++by_type[static_cast<std::size_t>(m.type)];
    std::size_t by_light[4] = {0, 0, 0, 0};
    std::uint64_t area_samples = 0;
    for (const Light& l : scene.lights) {
        ++by_light[static_cast<std::size_t>(l.type)];
        if (l.type == LightType::area) area_samples += static_cast<std::uint64_t>(l.samples);
    }
    std::size_t smooth = 0;
    for (const std::int32_t s : scene.shading_normals.smooth) smooth += s != 0 ? 1 : 0;
    out << "objects:    " << plural(scene.spheres.size(), "sphere") << ", " << plural(scene.triangles.size(), "triangle");
    if (scene.degenerate_triangles_skipped > 0)
        out << " (" << scene.degenerate_triangles_skipped << " degenerate mesh triangles skipped)";
    if (smooth > 0) out << ", " << smooth << " of them smooth (vertex normals)";
    if (scene.planes.size() > 0) out << ", " << plural(scene.planes.size(), "plane") << " (outside the BVH)";
    out << "\n";
    out << "materials:  " << scene.materials.size() << " (" << by_type[0] << " phong, " << by_type[1] << " mirror, "
        << by_type[2] << " dielectric)\n";
    out << "lights:     " << scene.lights.size() << " (" << by_light[0] << " point, " << by_light[1] << " directional";
    if (by_light[2] > 0) out << ", " << by_light[2] << " area with " << plural(area_samples, "sample") << " in all";
    if (by_light[3] > 0) out << ", " << by_light[3] << " spot";
    out << ")\n";
    for (const Light& l : scene.lights) {
        if (l.type == LightType::area)
            out << "light:      area, corner " << format(l.corner) << ", edge_u " << format(l.edge_u) << ", edge_v "
                << format(l.edge_v) << ", " << plural(static_cast<std::size_t>(l.samples), "shadow ray") << " per hit\n";
        else if (l.type == LightType::spot)
            out << "light:      spot, position " << format(l.position) << ", direction " << format(l.direction)
                << ", angle " << format(l.angle) << " degrees\n";
    }

    for (std::size_t i = 0; i < scene.planes.size(); ++i) {
        const Planes& p = scene.planes;
        out << "plane:      point " << format(Float3{p.px[i], p.py[i], p.pz[i]}) << ", normal "
            << format(Float3{p.nx[i], p.ny[i], p.nz[i]}) << ", material " << scene.materials[p.material[i]].name
            << "\n";
    }

    const SceneBounds b = scene_bounds(scene);
    if (b.empty)
        out << (scene.planes.size() == 0 ? "bounds:     empty (no objects)\n" : "bounds:     empty (planes only)\n");
    else
        out << "bounds:     min " << format(b.min) << ", max " << format(b.max) << "\n";

    for (const Material& m : scene.materials) {
        out << "material:   " << m.name << " (" << name(m.type) << ")";
        switch (m.type) {
        case MaterialType::phong:
            out << " ka " << format(m.ka) << " kd " << format(m.kd) << " ks " << format(m.ks) << " shininess "
                << format(m.shininess) << " km " << format(m.km);
            if (m.ka_checker.size > 0.f)
                out << " ka checker (b " << format(m.ka_checker.b) << ", size " << format(m.ka_checker.size) << ")";
            if (m.kd_checker.size > 0.f)
                out << " kd checker (b " << format(m.kd_checker.b) << ", size " << format(m.kd_checker.size) << ")";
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
