// Loading big scenes (docs/benchmarks.md, Loading): a 1M-sphere JSON scene and a 1M-triangle OBJ mesh, read and validated.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>

#include "scene/load.h"

namespace {

namespace fs = std::filesystem;

constexpr int sphere_count = 1 << 20;
constexpr int grid_columns = 512, grid_rows = 1024;  // 2 x 512 x 1024 = 1M triangles

/// Where the generated inputs live: $RT_BENCH_TMP, else the system's temp folder.
fs::path input_dir() {
    const char* env = std::getenv("RT_BENCH_TMP");
    fs::path dir = env != nullptr ? fs::path(env) : fs::temp_directory_path() / "raylanes_load_bench";
    fs::create_directories(dir);
    return dir;
}

const char* const header =
    R"({"camera":{"eye":[24,17,30],"look_at":[0,-0.5,0],"up":[0,1,0],"fov_y":47,"width":512,"height":512},)"
    R"("render":{"samples":1,"sampler":"center","max_depth":1,"background":[0.45,0.6,0.8],"ambient":[0.25,0.25,0.25],)"
    R"("shading":"blinn-phong","shadows":true,"tonemap":"srgb","seed":0},)"
    R"("materials":{"matte":{"type":"phong","ka":[0.25,0.22,0.2],"kd":[0.7,0.62,0.55],"ks":[0,0,0],"shininess":1}},)"
    R"("lights":[{"type":"directional","direction":[-0.6,-1.0,-0.45],"intensity":[0.9,0.9,0.85]}],)";

/// Writes `path` through a temp file, so an interrupted run leaves no half file behind.
template <class Write>
void write_once(const fs::path& path, Write&& write) {
    if (fs::exists(path)) return;
    const fs::path tmp = path.string() + ".tmp";
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (f == nullptr) throw std::runtime_error("cannot write " + tmp.string());
    write(f);
    std::fclose(f);
    fs::rename(tmp, path);
}

/// The 1M-sphere scene in the scaling scenes' compact format (about 97 MB): seeded random spheres in [-10, 10]^3,
/// one radius, overlaps allowed (its one definition: docs/benchmarks.md, "Procedural scenes").
fs::path sphere_scene() {
    const fs::path path = input_dir() / "spheres_1M.json";
    write_once(path, [](std::FILE* f) {
        std::mt19937 rng(20261217);
        std::uniform_real_distribution<double> coordinate(-9.9, 9.9);
        std::fprintf(f, "// %d spheres of radius 0.0360 in [-10, 10]^3 (bench/load_bench.cpp)\n%s\"objects\":[", sphere_count,
                     header);
        for (int i = 0; i < sphere_count; ++i) {
            const double x = coordinate(rng), y = coordinate(rng), z = coordinate(rng);
            std::fprintf(f, "%s{\"type\":\"sphere\",\"center\":[%.5f,%.5f,%.5f],\"radius\":0.0360,\"material\":\"matte\"}",
                         i == 0 ? "" : ",", x, y, z);
        }
        std::fprintf(f, "]}\n");
    });
    return path;
}

/// A 1M-triangle heightfield OBJ of three sines (laid out as the scaling terrain of scripts/gen_bench_scenes.py,
/// not the same surface) and a scene placing it.
fs::path terrain_scene() {
    const fs::path dir = input_dir();
    write_once(dir / "terrain_1M.obj", [](std::FILE* f) {
        std::fprintf(f, "# terrain heightfield, %d x %d cells, %d triangles (bench/load_bench.cpp)\n", grid_columns,
                     grid_rows, 2 * grid_columns * grid_rows);
        for (int j = 0; j <= grid_rows; ++j)
            for (int i = 0; i <= grid_columns; ++i) {
                const double x = -10 + 20.0 * i / grid_columns, z = -10 + 20.0 * j / grid_rows;
                const double h = 1.1 * std::sin(0.3 * x + 0.2 * z) + 0.4 * std::sin(1.3 * z - 0.7 * x + 1) +
                                 0.1 * std::sin(4.1 * x + 3.3 * z + 2);
                std::fprintf(f, "v %.5f %.5f %.5f\n", x, h, z);
            }
        const int stride = grid_columns + 1;
        for (int j = 0; j < grid_rows; ++j)
            for (int i = 0; i < grid_columns; ++i) {
                const int v00 = j * stride + i + 1, v10 = v00 + 1, v01 = v00 + stride, v11 = v01 + 1;
                std::fprintf(f, "f %d %d %d\nf %d %d %d\n", v00, v01, v11, v00, v11, v10);
            }
    });
    // Five names for the one OBJ (hard links, no extra space): the loader's cache of parsed
    // meshes (by path and text, four entries) must not turn a load into a lookup.
    for (int k = 0; k < 5; ++k) {
        const std::string name = "terrain_1M_" + std::to_string(k);
        if (!fs::exists(dir / (name + ".obj"))) fs::create_hard_link(dir / "terrain_1M.obj", dir / (name + ".obj"));
        write_once(dir / (name + ".json"), [&](std::FILE* f) {
            std::fprintf(f, "%s\"objects\":[{\"type\":\"mesh\",\"file\":\"%s.obj\",\"material\":\"matte\"}]}\n", header,
                         name.c_str());
        });
    }
    return dir / "terrain_1M_0.json";
}

/// rt::load_scene_file end to end: read, parse, validate, build the SoA arrays (not the BVH).
void BM_Load(benchmark::State& state, fs::path (*input)(), bool spheres) {
    std::string path = input().string();
    std::size_t primitives = 0;
    static int turn = 0;
    for (auto _ : state) {
        if (!spheres) path.replace(path.size() - 6, 1, std::to_string(turn++ % 5));  // terrain_1M_K.json
        const rt::Scene scene = rt::load_scene_file(path);
        primitives = spheres ? scene.spheres.size() : scene.triangles.size();
        benchmark::DoNotOptimize(primitives);
    }
    const fs::path file = spheres ? fs::path(path) : fs::path(path).replace_extension(".obj");
    state.counters["primitives"] = static_cast<double>(primitives);
    state.counters["file_MB"] = static_cast<double>(fs::file_size(file)) / 1e6;
    state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(primitives));
}

// Named without "sphere" and "triangle": the CTest smoke run (bench_smoke) must not generate 140 MB.
BENCHMARK_CAPTURE(BM_Load, json_1M_balls, sphere_scene, true)->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(5);
BENCHMARK_CAPTURE(BM_Load, obj_1M_terrain, terrain_scene, false)->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(5);

}  // namespace
