// The ray tree of one pixel, recorded from the scalar Whitted tracer itself (docs/vectorization.md, 6).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/float3.h"
#include "render/observer.h"
#include "render/scene_data.h"
#include "scene/scene.h"

namespace rt {

/// One light's Blinn-Phong term at a phong hit, as shade() computed it.
struct LightTerm {
    int light = 0;                  ///< index into the scene's lights
    Float3 to_light;                ///< l, unit
    float distance = 0;             ///< shadow segment length (infinite for directional lights)
    float n_dot_l = 0, n_dot_h = 0; ///< with n facing the incoming ray, h = normalize(l - d)
    Float3 diffuse, specular;       ///< kd I max(0, n.l) and ks I max(0, n.h)^p, before the path weight
    Float3 contribution;            ///< weight * (diffuse + specular): what lands if unblocked
    bool shadow_tested = false;     ///< false when the scene has shadows off
    bool blocked = false;
    std::int32_t blocker = -1;      ///< primitive id of the nearest blocker, -1 if none or unknown
};

/// The Fresnel split at a dielectric hit.
struct DielectricSplit {
    float ior = 1, eta = 1, cos_outside = 0, fresnel = 0, r = 0;
    bool schlick = true;             ///< false: the material's constant reflectance
    bool total_internal_reflection = false;
};

/// One film deposit of a node: a term's colour (already times the path weight) and its fixed point.
struct Deposit {
    Term term = Term::background;
    int light = -1;                         ///< for Term::light
    Float3 color;
    std::array<std::int64_t, 3> fixed{};    ///< to_fixed per channel: what the film adds
};

/// A reflect or refract ray a hit could spawn, and whether it was traced.
struct SpawnNote {
    bool exists = false;   ///< the material sends energy this way
    bool traced = false;   ///< false: max depth reached or weight below render.min_weight
    Float3 weight;
};

enum class RayKind : std::uint8_t { primary, reflect, refract };

/// A path ray of the tree and what happened at its end.
struct RayNode {
    RayKind kind = RayKind::primary;
    int sample = 0, depth = 0, parent = -1;
    Float3 origin, dir, weight, medium;
    bool hit = false;
    float t = 0;
    std::int32_t prim = -1;            ///< primitive id (spheres first, then triangles)
    bool on_sphere = false;
    std::int32_t index = -1;           ///< sphere or triangle index
    int material = -1;
    Float3 point, normal;              ///< geometric normal (outward for spheres)
    bool entering = false;
    Float3 beer;                       ///< Beer's transmittance over the ray's length
    Float3 weight_at_hit;              ///< weight * beer
    std::vector<LightTerm> lights;
    std::optional<DielectricSplit> dielectric;
    std::vector<Deposit> deposits;
    std::array<std::int64_t, 3> adds{};  ///< the node's deposits summed in fixed point
    SpawnNote reflect, refract;
    std::vector<int> children;         ///< indices into PixelTrace::nodes
};

/// The recorded trees of one pixel and its value through the film arithmetic.
struct PixelTrace {
    int x = 0, y = 0, samples = 1;
    std::optional<int> only_sample;           ///< set: one sample's own contribution
    std::vector<RayNode> nodes;               ///< every sample's tree, depth first
    std::vector<int> roots;                   ///< the primary ray of each traced sample
    std::vector<std::array<float, 2>> offsets;///< sample offset (u, v) per root
    std::array<std::int64_t, 3> sum{};        ///< the film tile's fixed-point sums
    bool deposits_match_film = false;         ///< the recorded deposits add up to `sum`
    Float3 linear;                            ///< film_value(sum, 1 / samples), or 1 for one sample
    std::array<std::uint8_t, 3> rgb8{};       ///< after the scene's tonemap, as the image writers do
};

/// Traces pixel (x, y) of `scene` (its camera size and render settings) through the scalar
/// renderer's own templates with a recording observer: every sample, or only `sample`.
/// `data` must be make_scene_data(scene). Preconditions: x, y inside the image, sample < samples.
[[nodiscard]] PixelTrace explain_pixel(const Scene& scene, const SceneData& data, int x, int y,
                                       std::optional<int> sample = std::nullopt);

[[nodiscard]] const char* term_name(Term term);
[[nodiscard]] const char* ray_kind_name(RayKind kind);

}  // namespace rt
