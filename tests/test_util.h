// Helpers shared by the formula, lane-equivalence and SIMD tests: bit views, ISA selection, formatting.
#pragma once

#include <catch2/catch.hpp>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <random>

#include "core/vec3.h"
#include "scene/scene.h"
#include "simd/isa.h"

namespace rt::test {

/// An empty scene named `path` with `camera` and one material, "grey" (kd 0.5): the primitive
/// tests' fixture, which never shades.
inline rt::Scene grey_scene(const std::string& path, const rt::CameraSpec& camera) {
    rt::Scene scene;
    scene.path = path;
    scene.camera = camera;
    rt::Material m;
    m.name = "grey";
    m.kd = {0.5f, 0.5f, 0.5f};
    scene.materials.push_back(m);
    return scene;
}

/// Random numbers from a fixed-seed std::mt19937: runs are repeatable, the seed is printed.
struct Rng {
    explicit Rng(std::uint32_t seed) : gen(seed) {}
    std::mt19937 gen;
    float uniform(float lo, float hi) { return std::uniform_real_distribution<float>(lo, hi)(gen); }
    int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(gen); }
    bool chance(double p) { return std::bernoulli_distribution(p)(gen); }
    /// A unit vector, uniform on the sphere (normalized in float, as the renderer does).
    rt::Vec3<float> unit() {
        std::normal_distribution<float> g(0.f, 1.f);
        for (;;) {
            const float x = g(gen), y = g(gen), z = g(gen);  // sequenced: the same on every compiler
            const rt::Vec3<float> v(x, y, z);
            if (rt::dot(v, v) > 1e-6f) return rt::normalize(v);
        }
    }
    rt::Vec3<float> in_box(float half) {
        const float x = uniform(-half, half), y = uniform(-half, half), z = uniform(-half, half);
        return rt::Vec3<float>(x, y, z);
    }
};


/// The 32 bits of a float (bit equality, not ==: tells -0 from +0 and NaN payloads apart).
[[nodiscard]] inline std::uint32_t bits(float f) {
    std::uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    return u;
}
[[nodiscard]] inline float from_bits(std::uint32_t u) {
    float f;
    std::memcpy(&f, &u, sizeof f);
    return f;
}

/// "0.333333343 (0x3eaaaaab)": the value and its bits, for failure messages.
[[nodiscard]] inline std::string describe(float f) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.9g (0x%08x)", double(f), unsigned(bits(f)));
    return buf;
}
[[nodiscard]] inline std::string describe_int(std::int32_t i) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%d (0x%08x)", int(i), unsigned(i));
    return buf;
}

/// Distance in units in the last place between two finite floats of the same sign.
[[nodiscard]] inline std::int64_t ulp_distance(float a, float b) {
    const auto ordered = [](float f) {
        const std::int64_t u = std::int64_t(bits(f) & 0x7fffffffu);
        return (bits(f) >> 31) != 0 ? -u : u;
    };
    const std::int64_t d = ordered(a) - ordered(b);
    return d < 0 ? -d : d;
}

/// The SIMD ISAs (sse4.2, avx2, avx512) this CPU can run. For each one it can't, the test
/// says so with WARN: a lane test that ran no ISA must not look like a pass.
[[nodiscard]] inline std::vector<simd::Isa> runnable_simd_isas() {
    std::vector<simd::Isa> out;
    for (simd::Isa isa : {simd::Isa::sse42, simd::Isa::avx2, simd::Isa::avx512}) {
        if (simd::cpu_supports(isa)) {
            out.push_back(isa);
        } else {
            WARN("skipping " << simd::isa_name(isa) << ": CPU lacks it");
        }
    }
    return out;
}

}  // namespace rt::test
