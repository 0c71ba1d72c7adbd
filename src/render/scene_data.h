// SceneData: the kernel-facing view of a Scene (flat SoA arrays, materials as a table, a camera frame).
#pragma once

#include <cstdint>
#include <vector>

#include "bvh/bvh.h"
#include "bvh/wide.h"
#include "core/camera.h"
#include "geometry/prim_id.h"
#include "scene/scene.h"

namespace rt {

/// A checker texture's columns (scene/scene.h, Checker): colour b and the cell size, 0 for none.
struct CheckerColumns {
    std::vector<float> b_r, b_g, b_b, size;
    bool any = false;  ///< some material has size > 0
};

/// Materials as SoA columns, so a lane can fetch its material's field by index (a gather).
struct MaterialTable {
    std::vector<std::int32_t> type;  ///< MaterialType as an int
    std::vector<float> ka_r, ka_g, ka_b, kd_r, kd_g, kd_b, ks_r, ks_g, ks_b, shininess;
    std::vector<float> km_r, km_g, km_b, ior, reflectance, schlick;  ///< schlick: 1 for Schlick, 0 for constant
    std::vector<float> att_r, att_g, att_b;
    CheckerColumns ka_checker, kd_checker;
};

/// Everything the kernels read; built once per render, immutable while rendering.
struct SceneData {
    const Spheres* spheres = nullptr;
    const Triangles* triangles = nullptr;
    const Planes* planes = nullptr;  ///< outside the BVH: tested beside it by every query (render/intersect.h)
    const TriangleShadingNormals* shading_normals = nullptr;  ///< empty, or one entry per triangle
    PrimitiveSet primitives;  ///< the arrays of every kind (the two above among them)
    PrimIds ids;              ///< how hit ids map to (kind, index)
    std::vector<std::int32_t> sphere_material, triangle_material, plane_material;
    MaterialTable materials;
    std::vector<Light> lights;
    CameraFrame camera;
    RenderSettings render;
    SamplerSpec sampler;
    Bvh bvh;       ///< over spheres and triangles together (binary, as built)
    WideBvh wide;  ///< the same tree collapsed to 8-wide nodes: what the kernels traverse
};

/// Builds the kernel view of `scene`, its BVH included (with `threads` threads); `scene` must
/// outlive the result.
[[nodiscard]] SceneData make_scene_data(const Scene& scene, int threads = 2);

}  // namespace rt
