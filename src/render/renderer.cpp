// Tile-parallel rendering: an atomic tile counter, one film tile and one set of counters per thread.
#include "render/renderer.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

#include "render/scene_data.h"

namespace rt {

const char* mode_name(Mode mode) {
    switch (mode) {
        case Mode::scalar: return "scalar";
        case Mode::packet: return "packet";
        case Mode::wavefront: return "wavefront";
    }
    return "?";
}

RenderResult render(const Scene& scene, const RenderOptions& options) {
    SceneData built;
    if (options.prebuilt == nullptr) built = make_scene_data(scene, std::max(1, options.threads));
    const SceneData& data = options.prebuilt ? *options.prebuilt : built;
    const simd::Isa isa = options.mode == Mode::scalar ? simd::Isa::scalar : options.isa;
    const Kernels& kernels = kernels_for(isa);

    RenderResult result;
    result.isa = isa;
    result.build_seconds = data.bvh.stats.build_seconds;
    result.lanes = kernels.lanes;
    const int width = scene.camera.width, height = scene.camera.height;
    result.image.width = width;
    result.image.height = height;
    result.image.rgb.assign(std::size_t(3) * std::size_t(width) * std::size_t(height), 0.f);

    const int ts = options.tile_size;
    const int tiles_x = (width + ts - 1) / ts, tiles_y = (height + ts - 1) / ts;
    const int tiles = tiles_x * tiles_y;
    const int threads = std::max(1, std::min(options.threads, tiles));
    const double inv_samples = 1.0 / double(scene.render.samples);
    std::atomic<int> next_tile{0}, done{0};
    std::vector<RenderCounters> counters(static_cast<std::size_t>(threads));
    std::mutex progress_mutex;

    const auto work = [&](int thread) {
        FilmTile film;
        while (true) {
            const int tile = options.next_tile ? options.next_tile(thread) : next_tile.fetch_add(1, std::memory_order_relaxed);
            if (tile < 0 || tile >= tiles) break;
            const int x0 = (tile % tiles_x) * ts, y0 = (tile / tiles_x) * ts;
            film.reset(x0, y0, std::min(ts, width - x0), std::min(ts, height - y0));
            kernels.render_tile(data, options.mode, film, counters[std::size_t(thread)]);
            // Each pixel belongs to one tile: threads write disjoint rows of the image.
            for (int y = 0; y < film.height; ++y) {
                for (int x = 0; x < film.width; ++x) {
                    const std::int64_t* s = film.sum.data() + std::size_t(3) * std::size_t(y * film.width + x);
                    float* out = result.image.rgb.data() + std::size_t(3) * (std::size_t(y0 + y) * std::size_t(width) + std::size_t(x0 + x));
                    for (int c = 0; c < 3; ++c) out[c] = film_value(s[c], inv_samples);
                }
            }
            const int finished = done.fetch_add(1, std::memory_order_relaxed) + 1;
            if (options.progress) {
                std::lock_guard<std::mutex> lock(progress_mutex);
                options.progress(double(finished) / double(tiles));
            }
        }
    };

    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
    work(0);
    for (std::thread& t : pool) t.join();
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (const RenderCounters& c : counters) result.counters.add(c);
    return result;
}

}  // namespace rt
