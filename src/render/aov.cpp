// AOVs: the counted passes over the tiles, their per-pixel values, and their files.
#include "render/aov.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <thread>

#include "core/error.h"
#include "image/atomic_file.h"
#include "image/false_colour.h"
#include "render/kernels.h"

namespace rt {

namespace {

constexpr AovKind all_kinds[] = {AovKind::lanes, AovKind::nodes, AovKind::tests, AovKind::depth, AovKind::rays};

/// Runs `kernels` over every tile of the image in `mode` with counters; returns the counts
/// per image pixel (an AovTile the size of the image).
AovTile count_tiles(const SceneData& data, const Kernels& kernels, Mode mode, int width, int height, int tile_size,
                    int thread_count) {
    AovTile image;
    image.reset(std::size_t(width) * std::size_t(height));
    const int ts = tile_size;
    const int tiles_x = (width + ts - 1) / ts, tiles_y = (height + ts - 1) / ts;
    const int tiles = tiles_x * tiles_y;
    const int threads = std::max(1, std::min(thread_count, tiles));
    std::atomic<int> next_tile{0};
    const auto work = [&]() {
        FilmTile film;
        AovTile counts;
        RenderCounters unused;
        while (true) {
            const int tile = next_tile.fetch_add(1, std::memory_order_relaxed);
            if (tile >= tiles) break;
            const int x0 = (tile % tiles_x) * ts, y0 = (tile / tiles_x) * ts;
            film.reset(x0, y0, std::min(ts, width - x0), std::min(ts, height - y0));
            counts.reset(std::size_t(film.width) * std::size_t(film.height));
            kernels.render_tile_counted(data, mode, film, unused, counts);
            // Each pixel belongs to one tile: threads write disjoint pixels.
            for (int y = 0; y < film.height; ++y) {
                for (int x = 0; x < film.width; ++x) {
                    const std::size_t from = std::size_t(y) * std::size_t(film.width) + std::size_t(x);
                    const std::size_t to = std::size_t(y0 + y) * std::size_t(width) + std::size_t(x0 + x);
                    image.lane_share[to] = counts.lane_share[from];
                    image.lane_rays[to] = counts.lane_rays[from];
                    image.nodes[to] = counts.nodes[from];
                    image.tests[to] = counts.tests[from];
                    image.rays[to] = counts.rays[from];
                    image.depth[to] = counts.depth[from];
                }
            }
        }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
    for (std::thread& t : pool) t.join();
    return image;
}

float value_of(const AovTile& counts, AovKind kind, std::size_t i) {
    switch (kind) {
        case AovKind::lanes:
            return counts.lane_rays[i] ? float(counts.lane_share[i] / double(counts.lane_rays[i])) : 0.f;
        case AovKind::nodes: return float(counts.nodes[i]);
        case AovKind::tests: return float(counts.tests[i]);
        case AovKind::depth: return float(std::max(counts.depth[i], 0));
        case AovKind::rays: return float(counts.rays[i]);
    }
    return 0.f;
}

}  // namespace

const char* aov_name(AovKind kind) {
    switch (kind) {
        case AovKind::lanes: return "lanes";
        case AovKind::nodes: return "nodes";
        case AovKind::tests: return "tests";
        case AovKind::depth: return "depth";
        case AovKind::rays: return "rays";
    }
    return "?";
}

std::string aov_caption(AovKind kind) {
    switch (kind) {
        case AovKind::lanes: return "lanes - live share of packet lanes";
        case AovKind::nodes: return "nodes - bvh nodes per pixel";
        case AovKind::tests: return "tests - primitive tests per pixel";
        case AovKind::depth: return "depth - deepest bounce";
        case AovKind::rays: return "rays - rays per pixel";
    }
    return "?";
}

std::vector<AovKind> parse_aov_list(const std::string& text) {
    std::vector<AovKind> out;
    std::size_t start = 0;
    while (true) {
        const std::size_t comma = text.find(',', start);
        const std::string name = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        bool found = false;
        for (AovKind k : all_kinds) {
            if (name != aov_name(k)) continue;
            if (std::find(out.begin(), out.end(), k) != out.end())
                throw Error("--aov: '" + name + "' is listed twice");
            out.push_back(k);
            found = true;
        }
        if (!found)
            throw Error("--aov: expected a comma-separated list of lanes, nodes, tests, depth, rays; got '" + name + "'");
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
    return out;
}

void AovTile::reset(std::size_t pixels) {
    lane_share.assign(pixels, 0.0);
    lane_rays.assign(pixels, 0);
    nodes.assign(pixels, 0);
    tests.assign(pixels, 0);
    rays.assign(pixels, 0);
    depth.assign(pixels, -1);
}

std::vector<AovImage> render_aovs(const Scene& scene, const RenderOptions& options, const std::vector<AovKind>& kinds) {
    SceneData built;
    if (options.prebuilt == nullptr) built = make_scene_data(scene, std::max(1, options.threads));
    const SceneData& data = options.prebuilt ? *options.prebuilt : built;
    const int width = scene.camera.width, height = scene.camera.height;
    const bool want_lanes = std::find(kinds.begin(), kinds.end(), AovKind::lanes) != kinds.end();
    const bool want_counts = std::any_of(kinds.begin(), kinds.end(), [](AovKind k) { return k != AovKind::lanes; });

    // The deterministic pass: every ray at width 1, one at a time, as the scalar reference traces it.
    AovTile counts;
    if (want_counts || options.mode == Mode::scalar)
        counts = count_tiles(data, kernels_for(simd::Isa::scalar), Mode::scalar, width, height, options.tile_size,
                             options.threads);
    // Lane use: the mode's own packets (scalar mode: the pass above, all lanes live).
    AovTile lanes;
    if (want_lanes && options.mode != Mode::scalar)
        lanes = count_tiles(data, kernels_for(options.isa), options.mode, width, height, options.tile_size,
                            options.threads);

    std::vector<AovImage> out;
    for (AovKind kind : kinds) {
        const AovTile& from = kind == AovKind::lanes && options.mode != Mode::scalar ? lanes : counts;
        AovImage aov{kind, GreyImage{width, height, {}}};
        aov.values.values.resize(std::size_t(width) * std::size_t(height));
        for (std::size_t i = 0; i < aov.values.values.size(); ++i) aov.values.values[i] = value_of(from, kind, i);
        out.push_back(std::move(aov));
    }
    return out;
}

std::string aov_path(const std::string& image_path, AovKind kind, const std::string& ext) {
    const std::filesystem::path p(image_path);
    std::filesystem::path name = p.stem();
    name += std::string(".aov-") + aov_name(kind) + ext;
    return (p.parent_path() / name).string();
}

void stage_aov_files(const std::string& image_path, const std::vector<AovImage>& aovs, OutputSet& outputs) {
    for (const AovImage& aov : aovs) {
        const std::string png = aov_path(image_path, aov.kind, ".png");
        const std::vector<std::uint8_t> bytes = encode_png(false_colour(aov.values, aov_caption(aov.kind)));
        if (bytes.empty()) throw Error(png + ": cannot write: encoding failed", 1);
        outputs.stage(png, bytes);
        outputs.stage(aov_path(image_path, aov.kind, ".pfm"), encode_pfm(aov.values));
    }
}

}  // namespace rt
