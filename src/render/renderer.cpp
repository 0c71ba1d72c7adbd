// Tile-parallel rendering: an atomic tile counter, one film tile and one set of counters per thread.
#include "render/renderer.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <new>
#include <thread>

#include "core/error.h"
#include "render/scene_data.h"
#include "render/work_bound.h"

namespace rt {

const char* mode_name(Mode mode) {
    switch (mode) {
        case Mode::scalar: return "scalar";
        case Mode::packet: return "packet";
        case Mode::wavefront: return "wavefront";
    }
    return "?";
}

namespace {

/// Calls `report(fraction)` every `period` from its own thread until stop(): the one caller of
/// the progress callback while the render runs, so what it reports never goes backwards.
class ProgressTicker {
public:
    ProgressTicker(const std::function<void(double)>& report, const std::atomic<std::uint64_t>& done,
                   std::uint64_t total)
        : report_(report), done_(done), total_(total) {
        if (report_) thread_ = std::thread([this] { run(); });
    }
    ~ProgressTicker() { stop(); }
    void stop() {
        if (!thread_.joinable()) return;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            stopping_ = true;
        }
        wake_.notify_all();
        thread_.join();
    }

private:
    void run() {
        std::unique_lock<std::mutex> lock(mutex_);
        while (!wake_.wait_for(lock, std::chrono::milliseconds(250), [this] { return stopping_; }))
            report_(double(done_.load(std::memory_order_relaxed)) / double(total_));
    }

    const std::function<void(double)>& report_;
    const std::atomic<std::uint64_t>& done_;
    std::uint64_t total_;
    std::mutex mutex_;
    std::condition_variable wake_;
    bool stopping_ = false;
    std::thread thread_;
};

std::string scene_prefix(const Scene& scene) { return scene.path.empty() ? std::string() : scene.path + ": "; }

}  // namespace

RenderResult render(const Scene& scene, const RenderOptions& options) {
    const int width = scene.camera.width, height = scene.camera.height;
    const int ts = options.tile_size;
    const int tiles_x = (width + ts - 1) / ts, tiles_y = (height + ts - 1) / ts;
    const int tiles = tiles_x * tiles_y;
    const int threads = std::max(1, std::min(options.threads, tiles));

    // Bounded work and memory (docs/security.md): refused before anything is built.
    check_work_bound(scene);
    check_memory(scene, work_bound(scene), options.mode, threads);

    SceneData built;
    if (options.prebuilt == nullptr) {
        try {
            built = make_scene_data(scene, std::max(1, options.threads));
        } catch (const std::bad_alloc&) {
            throw Error(scene_prefix(scene) + "out of memory while building the BVH of " +
                        std::to_string(scene.spheres.size() + scene.triangles.size()) + " primitives");
        }
    }
    const SceneData& data = options.prebuilt ? *options.prebuilt : built;
    const simd::Isa isa = options.mode == Mode::scalar ? simd::Isa::scalar : options.isa;
    const Kernels& kernels = kernels_for(isa);

    RenderResult result;
    result.isa = isa;
    result.build_seconds = data.bvh.stats.build_seconds;
    result.lanes = kernels.lanes;
    result.image.width = width;
    result.image.height = height;
    try {
        result.image.rgb.assign(std::size_t(3) * std::size_t(width) * std::size_t(height), 0.f);
    } catch (const std::bad_alloc&) {
        throw Error(scene_prefix(scene) + "out of memory for the " + std::to_string(width) + " x " +
                    std::to_string(height) + " image", 1);
    }

    const double inv_samples = 1.0 / double(scene.render.samples);
    std::atomic<int> next_tile{0};
    // Progress in pixel-samples, counted by the tile renderers a row of pixel blocks at a time.
    std::atomic<std::uint64_t> samples_done{0};
    // The tiles to render: all, or those overlapping options.window.
    const auto wanted = [&](int tile) {
        if (!options.window) return true;
        const PixelWindow& w = *options.window;
        const int x0 = (tile % tiles_x) * ts, y0 = (tile / tiles_x) * ts;
        return x0 < w.x1 && x0 + ts > w.x0 && y0 < w.y1 && y0 + ts > w.y0;
    };
    std::uint64_t pixels_wanted = 0;
    for (int tile = 0; tile < tiles; ++tile)
        if (wanted(tile))
            pixels_wanted += std::uint64_t(std::min(ts, width - (tile % tiles_x) * ts)) *
                             std::uint64_t(std::min(ts, height - (tile / tiles_x) * ts));
    const std::uint64_t samples_total = pixels_wanted * std::uint64_t(scene.render.samples);
    std::vector<RenderCounters> counters(static_cast<std::size_t>(threads));
    std::mutex error_mutex;
    std::exception_ptr error;

    const auto work = [&](int thread) {
        try {
            FilmTile film;
            film.progress = &samples_done;
            while (true) {
                const int tile = options.next_tile ? options.next_tile(thread) : next_tile.fetch_add(1, std::memory_order_relaxed);
                if (tile < 0 || tile >= tiles) break;
                if (!wanted(tile)) continue;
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
            }
        } catch (...) {
            // A thread must not let an exception escape (std::terminate): keep the first, stop the others.
            std::lock_guard<std::mutex> lock(error_mutex);
            if (!error) error = std::current_exception();
            next_tile.store(tiles, std::memory_order_relaxed);
        }
    };

    const auto t0 = std::chrono::steady_clock::now();
    {
        ProgressTicker ticker(options.progress, samples_done, std::max<std::uint64_t>(1, samples_total));
        std::vector<std::thread> pool;
        try {
            for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
        } catch (...) {
            // No more threads (std::system_error): the ones started finish the tiles.
        }
        work(0);
        for (std::thread& t : pool) t.join();
    }
    if (error) {
        try {
            std::rethrow_exception(error);
        } catch (const std::bad_alloc&) {
            throw Error(scene_prefix(scene) + "out of memory while rendering", 1);
        }
    }
    if (options.progress) options.progress(1.0);
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (const RenderCounters& c : counters) result.counters.add(c);
    return result;
}

}  // namespace rt
