// The scene overrides every rendering command takes (--width, --height, --samples, --max-depth,
// --seed, --sampler, --max-rays-per-sample): parsed, applied and checked in one place.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "scene/scene.h"

namespace rt::app {

struct SceneOverrides {
    std::optional<int> width, height, samples, max_depth;
    std::optional<std::uint32_t> seed;
    std::optional<Sampler> sampler;
    std::optional<std::uint64_t> max_rays_per_sample;
};

/// If `flag` is one of the overrides, reads its value through `value` (which throws for a
/// missing one), checks its range (rt::Error(2), app/usage.h parse_integer) and returns true.
bool parse_override(const std::string& flag, const std::function<std::string()>& value, SceneOverrides& o);

/// Applies the overrides to `scene` and checks the result as the scene loader would (at most
/// 2^28 pixels; a perfect square of samples for the jittered sampler): rt::Error(2).
void apply_overrides(const SceneOverrides& o, Scene& scene);

}  // namespace rt::app
