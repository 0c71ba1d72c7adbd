// Scene: everything a render needs, validated, in structure-of-arrays form (docs/scene-format.md).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/float3.h"
#include "core/tonemap.h"

namespace rt {

enum class MaterialType : std::uint8_t { phong, mirror, dielectric };
enum class Fresnel : std::uint8_t { schlick, constant };

/// One material; only the fields of its `type` are meaningful (others stay zero).
struct Material {
    std::string name;
    MaterialType type = MaterialType::phong;
    Float3 ka, kd, ks;       ///< phong: ambient, diffuse, specular coefficients
    float shininess = 1.f;   ///< phong: Blinn-Phong exponent p
    Float3 km;               ///< phong and mirror: mirror reflection coefficient
    float ior = 1.f;         ///< dielectric: index of refraction (paired with vacuum, 1.0)
    Fresnel fresnel = Fresnel::schlick;
    float reflectance = 0.f; ///< dielectric with constant fresnel: reflected share r
    Float3 attenuation;      ///< dielectric: Beer's law coefficient a per unit length
};

enum class LightType : std::uint8_t { point, directional };

struct Light {
    LightType type = LightType::point;
    Float3 position;   ///< point lights
    Float3 direction;  ///< directional lights: the way the light travels, unit length after loading
    Float3 intensity;
};

struct CameraSpec {
    Float3 eye, look_at, up;
    float fov_y = 45.f;  ///< vertical field of view, degrees, in (0, 180)
    int width = 0, height = 0;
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

/// Spheres, one array per field (SoA). Index i of every array is sphere i.
struct Spheres {
    std::vector<float> cx, cy, cz, radius;
    std::vector<std::uint32_t> material;  ///< index into Scene::materials
    [[nodiscard]] std::size_t size() const { return radius.size(); }
};

/// Triangles, one array per field (SoA): vertices a, b, c and the unit geometric normal
/// n = normalize((b-a) x (c-a)), precomputed at load time.
struct Triangles {
    std::vector<float> ax, ay, az, bx, by, bz, cx, cy, cz, nx, ny, nz;
    std::vector<std::uint32_t> material;
    [[nodiscard]] std::size_t size() const { return material.size(); }
};

struct Scene {
    std::string path;  ///< the scene file as given ("<default>" for the built-in scene)
    CameraSpec camera;
    RenderSettings render;
    std::vector<Material> materials;
    std::vector<Light> lights;
    Spheres spheres;
    Triangles triangles;
    std::size_t degenerate_triangles_skipped = 0;
};

}  // namespace rt
