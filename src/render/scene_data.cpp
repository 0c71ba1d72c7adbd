// SceneData construction: flattening a validated Scene for the kernels.
#include "render/scene_data.h"

#include <chrono>
#include <cmath>

namespace rt {
namespace {

Float3 sub(Float3 a, Float3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Float3 cross3(Float3 a, Float3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
Float3 unit(Float3 a) {
    const float len = std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
    return {a.x / len, a.y / len, a.z / len};
}

void add_checker(CheckerColumns& c, const Checker& checker) {
    c.b_r.push_back(checker.b.x); c.b_g.push_back(checker.b.y); c.b_b.push_back(checker.b.z);
    c.size.push_back(checker.size);
    c.any = c.any || checker.size > 0.f;
}

}  // namespace

SceneData make_scene_data(const Scene& scene, int threads) {
    SceneData data;
    data.spheres = &scene.spheres;
    data.triangles = &scene.triangles;
    data.shading_normals = &scene.shading_normals;
    data.primitives = scene.primitives();
    data.planes = &scene.planes;
    data.ids = PrimIds(data.primitives, scene.planes.size());
    data.sphere_material.assign(scene.spheres.material.begin(), scene.spheres.material.end());
    data.triangle_material.assign(scene.triangles.material.begin(), scene.triangles.material.end());
    data.plane_material.assign(scene.planes.material.begin(), scene.planes.material.end());
    MaterialTable& t = data.materials;
    for (const Material& m : scene.materials) {
        t.type.push_back(std::int32_t(m.type));
        t.ka_r.push_back(m.ka.x); t.ka_g.push_back(m.ka.y); t.ka_b.push_back(m.ka.z);
        t.kd_r.push_back(m.kd.x); t.kd_g.push_back(m.kd.y); t.kd_b.push_back(m.kd.z);
        t.ks_r.push_back(m.ks.x); t.ks_g.push_back(m.ks.y); t.ks_b.push_back(m.ks.z);
        t.shininess.push_back(m.shininess);
        t.km_r.push_back(m.km.x); t.km_g.push_back(m.km.y); t.km_b.push_back(m.km.z);
        t.ior.push_back(m.ior);
        t.reflectance.push_back(m.reflectance);
        t.schlick.push_back(m.fresnel == Fresnel::schlick ? 1.f : 0.f);
        t.att_r.push_back(m.attenuation.x); t.att_g.push_back(m.attenuation.y); t.att_b.push_back(m.attenuation.z);
        add_checker(t.ka_checker, m.ka_checker);
        add_checker(t.kd_checker, m.kd_checker);
    }
    data.lights = scene.lights;
    for (Light& l : data.lights)
        if (l.type == LightType::directional) l.direction = unit(l.direction);

    const CameraSpec& c = scene.camera;
    CameraFrame& f = data.camera;
    f.eye = c.eye;
    f.forward = unit(sub(c.look_at, c.eye));
    f.right = unit(cross3(f.forward, c.up));
    f.up = cross3(f.right, f.forward);
    f.half_h = float(std::tan(double(c.fov_y) * 3.14159265358979323846 / 360.0));
    f.half_w = f.half_h * float(c.width) / float(c.height);
    f.width = c.width;
    f.height = c.height;
    f.aperture = c.aperture;
    f.focus_distance = c.focus_distance > 0.f ? c.focus_distance : 1.f;

    data.bvh = build_bvh(data.primitives, threads);
    const auto t0 = std::chrono::steady_clock::now();
    data.wide = collapse_bvh(data.bvh, data.primitives, threads);
    data.bvh.stats.build_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    data.render = scene.render;
    data.sampler.kind = int(scene.render.sampler);
    data.sampler.seed = scene.render.seed;
    data.sampler.strata = 1;
    if (scene.render.sampler == Sampler::jittered)
        while ((data.sampler.strata + 1) * (data.sampler.strata + 1) <= scene.render.samples) ++data.sampler.strata;
    return data;
}

}  // namespace rt
