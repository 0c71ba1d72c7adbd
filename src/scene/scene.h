// Scene: everything a render needs, validated, in structure-of-arrays form (docs/scene-format.md).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/float3.h"
#include "core/tonemap.h"
#include "geometry/kinds.h"
#include "scene/shading_normals.h"

namespace rt {

enum class MaterialType : std::uint8_t { phong, mirror, dielectric };
enum class Fresnel : std::uint8_t { schlick, constant };

/// A 3D checker of world position (docs/scene-format.md, "Checker textures"): the cell
/// (i, j, k) = floor(p / size) shows the plain colour (`kd` or `ka`) when i + j + k is even,
/// `b` when it is odd. `size` 0: no checker, the plain colour everywhere.
struct Checker {
    Float3 b;
    float size = 0.f;
};

/// One material; only the fields of its `type` are meaningful (others stay zero).
struct Material {
    std::string name;
    MaterialType type = MaterialType::phong;
    Float3 ka, kd, ks;       ///< phong: ambient, diffuse, specular coefficients
    Checker ka_checker, kd_checker;  ///< phong: ka / kd is the checker's colour a when size > 0
    float shininess = 1.f;   ///< phong: Blinn-Phong exponent p
    Float3 km;               ///< phong and mirror: mirror reflection coefficient
    float ior = 1.f;         ///< dielectric: index of refraction (paired with vacuum, 1.0)
    Fresnel fresnel = Fresnel::schlick;
    float reflectance = 0.f; ///< dielectric with constant fresnel: reflected share r
    Float3 attenuation;      ///< dielectric: Beer's law coefficient a per unit length
};

enum class LightType : std::uint8_t { point, directional, area, spot };

struct Light {
    LightType type = LightType::point;
    Float3 position;   ///< point and spot lights
    Float3 direction;  ///< directional: the way the light travels; spot: the cone's axis; unit after loading
    Float3 intensity;  ///< area lights: the whole rectangle's, shared by its samples
    Float3 corner, edge_u, edge_v;  ///< area: the rectangle corner + s edge_u + t edge_v, s, t in [0, 1]
    int samples = 1;                ///< area: shadow rays per hit, strata x strata
    int strata = 1;
    float angle = 0.f;              ///< spot: the cone's half-angle, degrees, in (0, 180]
    float cos_angle = 0.f;          ///< spot: cos(angle), rounded once from double
};

struct CameraSpec {
    Float3 eye, look_at, up;
    float fov_y = 45.f;  ///< vertical field of view, degrees, in (0, 180)
    int width = 0, height = 0;
    float aperture = 0.f;        ///< lens diameter, >= 0; 0: a pinhole
    float focus_distance = 0.f;  ///< > 0 after loading; default |look_at - eye|
};

enum class Sampler : std::uint8_t { center, jittered, random };
enum class Shading : std::uint8_t { blinn_phong, flat };

struct RenderSettings {
    int samples = 1;
    Sampler sampler = Sampler::center;
    int max_depth = 5;
    Float3 background, ambient;
    Shading shading = Shading::blinn_phong;
    bool shadows = true;
    Tonemap tonemap = Tonemap::clamp;
    std::uint32_t seed = 0;
    float min_weight = 1.f / 1024.f;
    /// The most rays per sample the scene's worst case may need (docs/security.md).
    std::uint64_t max_rays_per_sample = std::uint64_t{1} << 16;
};

struct Scene {
    std::string path;  ///< the scene file as given ("<default>" for the built-in scene)
    CameraSpec camera;
    RenderSettings render;
    std::vector<Material> materials;
    std::vector<Light> lights;
    Spheres spheres;
    Triangles triangles;
    Planes planes;  ///< unbounded: outside the BVH (geometry/planes.h)
    TriangleShadingNormals shading_normals;  ///< empty, or one entry per triangle
    std::size_t degenerate_triangles_skipped = 0;

    /// The primitive arrays of every kind, for the BVH and the id space (geometry/kinds.h).
    [[nodiscard]] PrimitiveSet primitives() const { return {&spheres, &triangles}; }
};

}  // namespace rt
