// Tile-parallel rendering: an atomic tile counter, one film tile and one set of counters per thread,
// threads kept from one render to the next.
#include "render/renderer.h"

#include <time.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <new>
#include <thread>
#include <utility>

#include "core/error.h"
#include "core/worker_pool.h"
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

/// Calls `report(done() / total)` every 250 ms from its own thread until stop(): the one caller of
/// the progress callback while the render runs, so what it reports never goes backwards.
class ProgressTicker {
public:
    ProgressTicker(const std::function<void(double)>& report, std::function<std::uint64_t()> done, std::uint64_t total)
        : report_(report), done_(std::move(done)), total_(total) {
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
            report_(double(done_()) / double(total_));
    }

    const std::function<void(double)>& report_;
    std::function<std::uint64_t()> done_;
    std::uint64_t total_;
    std::mutex mutex_;
    std::condition_variable wake_;
    bool stopping_ = false;
    std::thread thread_;
};

/// CPU seconds the calling thread has run.
double thread_cpu_seconds() {
    timespec ts{};
    if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0;
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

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
    // The kept threads wake while this thread builds the BVH (core/worker_pool.h).
    if (threads > 1) worker_pool().prepare(threads);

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
    // With every tile rendered, every pixel is written by its tile: the image is not zeroed first
    // (image/image.h, PixelVector), so its pages are first touched by the rendering threads.
    const bool every_tile = !options.window && !options.next_tile;
    const std::optional<Tonemap> rgb8 = options.next_tile ? std::nullopt : options.rgb8;
    const bool floats = options.float_image || !rgb8;
    const std::size_t values = std::size_t(3) * std::size_t(width) * std::size_t(height);
    try {
        if (floats) {
            if (every_tile) result.image.rgb.resize(values);
            else result.image.rgb.assign(values, 0.f);
        }
        if (rgb8) {
            if (every_tile) result.rgb8.resize(values);
            else result.rgb8.assign(values, 0);
        }
    } catch (const std::bad_alloc&) {
        throw Error(scene_prefix(scene) + "out of memory for the " + std::to_string(width) + " x " +
                    std::to_string(height) + " image", 1);
    }

    const double inv_samples = 1.0 / double(scene.render.samples);
    // The one variable both threads write while they render, on a cache line of its own: next to
    // the values the threads read at every tile (the captures of `work` below), each fetch_add
    // would take those lines from the other thread's cache.
    struct alignas(64) TileCounter {
        std::atomic<int> next{0};
    } next_tile;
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
    // Per thread, on its own cache lines: the counters and times each thread updates as it goes,
    // and its progress in pixel-samples (a row of pixel blocks at a time, only with a progress
    // callback). One shared progress counter, added to with or without a callback, was a cache line
    // the two threads took from each other once per row of pixel blocks per sample (16 times a
    // 4-sample tile at AVX-512, 64 in scalar mode): about 120 ns each, up to 15% of a 2-thread
    // 2 ms frame (docs/benchmarks.md, "Small frames and two threads, session 10").
    struct alignas(64) PerThread {
        RenderCounters counters;
        ThreadTime time;
        std::atomic<std::uint64_t> samples_done{0};
    };
    std::vector<PerThread> per_thread(static_cast<std::size_t>(threads));
    std::mutex error_mutex;
    std::exception_ptr error;

    const auto work = [&](int thread) {
        PerThread& mine = per_thread[std::size_t(thread)];
        const double cpu0 = thread_cpu_seconds();
        try {
            FilmTile film;
            if (options.progress) film.progress = &mine.samples_done;
            // Without the float image, each row's floats go through this buffer to the 8 bits.
            std::vector<float> row_floats(floats ? 0 : std::size_t(3) * std::size_t(ts));
            while (true) {
                const int tile = options.next_tile ? options.next_tile(thread) : next_tile.next.fetch_add(1, std::memory_order_relaxed);
                if (tile < 0 || tile >= tiles) break;
                if (!wanted(tile)) continue;
                const auto tile_start = std::chrono::steady_clock::now();
                const int x0 = (tile % tiles_x) * ts, y0 = (tile / tiles_x) * ts;
                film.reset(x0, y0, std::min(ts, width - x0), std::min(ts, height - y0));
                kernels.render_tile(data, options.mode, film, mine.counters);
                // Each pixel belongs to one tile: threads write disjoint rows of the image.
                for (int y = 0; y < film.height; ++y) {
                    const std::size_t first = std::size_t(3) * (std::size_t(y0 + y) * std::size_t(width) + std::size_t(x0));
                    const std::int64_t* s = film.sum.data() + std::size_t(3) * std::size_t(y * film.width);
                    float* out = floats ? result.image.rgb.data() + first : row_floats.data();
                    const std::size_t row = std::size_t(3) * std::size_t(film.width);
                    for (std::size_t c = 0; c < row; ++c) out[c] = film_value(s[c], inv_samples);
                    if (rgb8) to_8bit(out, row, *rgb8, result.rgb8.data() + first);
                }
                ++mine.time.tiles;
                mine.time.busy_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - tile_start).count();
            }
        } catch (...) {
            // A thread must not let an exception escape (std::terminate): keep the first, stop the others.
            std::lock_guard<std::mutex> lock(error_mutex);
            if (!error) error = std::current_exception();
            next_tile.next.store(tiles, std::memory_order_relaxed);
        }
        mine.time.cpu_seconds = thread_cpu_seconds() - cpu0;
    };

    const auto t0 = std::chrono::steady_clock::now();
    {
        const auto samples_done = [&per_thread] {
            std::uint64_t n = 0;
            for (const PerThread& t : per_thread) n += t.samples_done.load(std::memory_order_relaxed);
            return n;
        };
        ProgressTicker ticker(options.progress, samples_done, std::max<std::uint64_t>(1, samples_total));
        worker_pool().run(threads, work);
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
    for (const PerThread& t : per_thread) {
        result.counters.add(t.counters);
        result.thread_times.push_back(t.time);
    }
    return result;
}

}  // namespace rt
