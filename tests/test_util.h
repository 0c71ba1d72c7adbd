// Helpers shared by the tests: bit views, ISA selection, formatting, scratch folders and running the raylanes CLI.
#pragma once

#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <random>

#include "core/error.h"
#include "core/vec3.h"
#include "render/renderer.h"
#include "scene/load.h"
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

/// The message of the rt::Error that parsing `text` as scene file `path` throws (checked to be a
/// bad-input error, exit code 2), or "no error".
[[nodiscard]] inline std::string scene_error(const std::string& text, const std::string& path = "t.json") {
    try {
        (void)rt::parse_scene(text, path);
    } catch (const rt::Error& e) {
        CHECK(e.exit_code() == 2);
        return e.what();
    }
    return "no error";
}

/// `scene` rendered in `mode` at `isa` on `threads` threads (from `prebuilt` scene data if given),
/// every other option at its default.
[[nodiscard]] inline rt::RenderResult render_with(const rt::Scene& scene, rt::Mode mode, rt::simd::Isa isa, int threads,
                                                  const rt::SceneData* prebuilt = nullptr) {
    rt::RenderOptions o;
    o.mode = mode;
    o.isa = isa;
    o.threads = threads;
    o.prebuilt = prebuilt;
    return rt::render(scene, o);
}

/// The bytes of file `p` ("" if it cannot be read).
[[nodiscard]] inline std::string file_bytes(const std::filesystem::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

/// Writes `text` to `p`, replacing what was there.
inline void write_file(const std::filesystem::path& p, const std::string& text) {
    std::ofstream(p, std::ios::binary) << text;
}

/// A fresh, empty folder RT_TEST_TMP/`name`. CTest runs the test cases in parallel processes, so
/// every test case takes a name of its own (its file's prefix and a word).
inline std::filesystem::path scratch_dir(const std::string& name) {
    const std::filesystem::path dir = std::filesystem::path(RT_TEST_TMP) / name;
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

/// A path under RT_TEST_TMP that no other call, in this process or another, returns: the
/// process id and a counter in its name.
[[nodiscard]] inline std::filesystem::path unique_tmp_path(const std::string& stem) {
    static std::atomic<unsigned> counter{0};
    std::filesystem::create_directories(RT_TEST_TMP);
    return std::filesystem::path(RT_TEST_TMP) /
           (stem + "." + std::to_string(long(getpid())) + "." + std::to_string(counter++));
}

/// The raylanes binary the CLI tests run: $RAYLANES_EXE if set (to test another build), else the
/// one built with the tests.
[[nodiscard]] inline std::string raylanes_exe() {
    const char* e = std::getenv("RAYLANES_EXE");
    return e != nullptr && *e != '\0' ? e : RT_RAYLANES_EXE;
}

/// What one run of a command gave.
struct CliRun {
    int exit_code = -1;  ///< -1 when it did not exit (killed by a signal)
    std::string out, err;
};

/// Runs `sh -c "cd DIR && PREFIX COMMAND"` and captures its standard output and error in files
/// of `unique_tmp_path` (read, then removed), so DIR holds only what the command writes.
/// PREFIX: e.g. "timeout 60" or "ulimit -f 1;". `stdout_to`, if not empty, redirects standard
/// output instead of capturing it (e.g. ">/dev/full"; `out` is then empty).
inline CliRun run_in(const std::filesystem::path& dir, const std::string& command, const std::string& prefix = "",
                     const std::string& stdout_to = "") {
    const std::filesystem::path out = unique_tmp_path("run.out"), err = unique_tmp_path("run.err");
    const std::string cmd = "cd '" + dir.string() + "' && " + prefix + " " + command + " " +
                            (stdout_to.empty() ? ">'" + out.string() + "'" : stdout_to) + " 2>'" + err.string() + "'";
    const int status = std::system(cmd.c_str());
    CliRun run{WIFEXITED(status) ? WEXITSTATUS(status) : -1, file_bytes(out), file_bytes(err)};
    std::filesystem::remove(out);
    std::filesystem::remove(err);
    return run;
}

/// Runs `raylanes ARGS` in folder `dir` through `run_in` (same `prefix` and `stdout_to`), with
/// standard input from /dev/null unless ARGS redirect it.
inline CliRun run_raylanes(const std::string& args, const std::filesystem::path& dir, const std::string& prefix = "",
                           const std::string& stdout_to = "") {
    std::string command = "'";  // appended piecewise: GCC 12's -Wrestrict misfires on "'" + std::string
    command += raylanes_exe();
    command += "' </dev/null ";
    command += args;
    return run_in(dir, command, prefix, stdout_to);
}

}  // namespace rt::test
