// The scene overrides of the rendering commands (render, explain): one parser, one set of checks.
#include "app/overrides.h"

#include <cmath>

#include "app/usage.h"
#include "core/error.h"

namespace rt::app {

bool parse_override(const std::string& flag, const std::function<std::string()>& value, SceneOverrides& o) {
    if (flag == "--width") {
        o.width = int(parse_integer(flag, value(), 1, 65536));
    } else if (flag == "--height") {
        o.height = int(parse_integer(flag, value(), 1, 65536));
    } else if (flag == "--samples") {
        o.samples = int(parse_integer(flag, value(), 1, 1 << 20));
    } else if (flag == "--max-depth") {
        o.max_depth = int(parse_integer(flag, value(), 0, 1000));
    } else if (flag == "--seed") {
        o.seed = std::uint32_t(parse_integer(flag, value(), 0, 4294967295LL));
    } else if (flag == "--max-rays-per-sample") {
        o.max_rays_per_sample = std::uint64_t(parse_integer(flag, value(), 1, 1LL << 53));
    } else if (flag == "--sampler") {
        const std::string m = value();
        if (m == "center") o.sampler = Sampler::center;
        else if (m == "jittered") o.sampler = Sampler::jittered;
        else if (m == "random") o.sampler = Sampler::random;
        else throw Error("--sampler: expected center, jittered or random, got '" + m + "'");
    } else {
        return false;
    }
    return true;
}

void apply_overrides(const SceneOverrides& o, Scene& scene) {
    if (o.width) scene.camera.width = *o.width;
    if (o.height) scene.camera.height = *o.height;
    if (o.samples) scene.render.samples = *o.samples;
    if (o.max_depth) scene.render.max_depth = *o.max_depth;
    if (o.seed) scene.render.seed = *o.seed;
    if (o.sampler) scene.render.sampler = *o.sampler;
    if (o.max_rays_per_sample) scene.render.max_rays_per_sample = *o.max_rays_per_sample;
    if (std::uint64_t(scene.camera.width) * std::uint64_t(scene.camera.height) > (std::uint64_t(1) << 28))
        throw Error("--width/--height: " + std::to_string(scene.camera.width) + "x" +
                    std::to_string(scene.camera.height) + " is more than 2^28 pixels");
    if (scene.render.sampler == Sampler::jittered) {
        const int n = int(std::lround(std::sqrt(double(scene.render.samples))));
        if (n * n != scene.render.samples)
            throw Error(std::string(o.sampler ? "--sampler jittered" : "--samples") +
                        ": the jittered sampler needs a perfect square (n x n strata) of samples, got " +
                        std::to_string(scene.render.samples));
    }
}

}  // namespace rt::app
