// Distributed rendering with MPI: agreement before the frame, tiles from a shared counter, a gather onto rank 0; built as the module raylanes_mpi.so.
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <functional>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "app/distributed.h"
#include "app/distributed_module.h"
#include "app/mpi_tile_counter.h"
#include "core/error.h"
#include "render/scene_data.h"

namespace rt::app {
namespace {

/// The executable's functions (given when the module is opened): the module links only MPI.
const DistributedHost* host = nullptr;

using Clock = std::chrono::steady_clock;
double seconds_between(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

/// CPU seconds used by every thread of this process so far.
double process_cpu_seconds() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) + double(t.tv_nsec) * 1e-9;
}

/// Where the job is: errors are handled differently before, during and after the frame.
enum class Phase { single, setup, setup_failed, rendering, done };

struct State {
    bool initialised = false;
    int rank = 0, size = 1;
    Phase phase = Phase::single;
};
State state;

/// Test-only (tests/mpi_test.sh): RAYLANES_TEST_KILL_RANK=K makes rank K raise SIGKILL when it
/// asks for a tile after finishing its first one, to check that a dead rank fails the job.
int kill_rank() {
    const char* v = std::getenv("RAYLANES_TEST_KILL_RANK");
    return v != nullptr && *v != '\0' ? std::atoi(v) : -1;
}

/// FNV-1a over the bytes of everything that decides the image: ranks must all render one frame.
struct Fingerprint {
    std::uint64_t h = 14695981039346656037ull;
    void bytes(const void* p, std::size_t n) {
        const auto* b = static_cast<const unsigned char*>(p);
        for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
    }
    template <class T>
    void vec(const std::vector<T>& v) {
        const std::uint64_t n = v.size();
        bytes(&n, sizeof n);
        if (!v.empty()) bytes(v.data(), v.size() * sizeof(T));
    }
    template <class T>
    void value(const T& v) { bytes(&v, sizeof v); }
};

std::uint64_t frame_fingerprint(const Scene& s, const RenderOptions& o) {
    Fingerprint f;
    f.value(s.camera.width);
    f.value(s.camera.height);
    f.value(s.render.samples);
    f.value(s.render.max_depth);
    f.value(s.render.seed);
    f.value(o.tile_size);
    f.vec(s.spheres.cx); f.vec(s.spheres.cy); f.vec(s.spheres.cz); f.vec(s.spheres.radius); f.vec(s.spheres.material);
    f.vec(s.triangles.ax); f.vec(s.triangles.ay); f.vec(s.triangles.az);
    f.vec(s.triangles.bx); f.vec(s.triangles.by); f.vec(s.triangles.bz);
    f.vec(s.triangles.cx); f.vec(s.triangles.cy); f.vec(s.triangles.cz); f.vec(s.triangles.material);
    f.value(s.materials.size());
    f.value(s.lights.size());
    return f.h;
}

struct Outcome {
    int code = 0;
    std::string message;
};

/// Collective: every rank brings its own status (and, when fine, its frame's fingerprint); all
/// leave with the same outcome, the lowest failing rank's error (its exit code to all, its
/// message to rank 0).
Outcome agree(int code, const std::string& message, std::uint64_t fingerprint) {
    int mine[2] = {code, code != 0 ? -state.rank : -state.size};
    int all[2] = {0, 0};
    MPI_Allreduce(mine, all, 2, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    if (all[0] == 0) {
        std::uint64_t lo = 0, hi = 0;
        MPI_Allreduce(&fingerprint, &lo, 1, MPI_UINT64_T, MPI_MIN, MPI_COMM_WORLD);
        MPI_Allreduce(&fingerprint, &hi, 1, MPI_UINT64_T, MPI_MAX, MPI_COMM_WORLD);
        if (lo == hi) return {};
        return {2, "the ranks disagree about the frame: the scene, its meshes or the flags that change the image "
                   "(--width, --height, --samples, --max-depth, --seed) differ between ranks"};
    }
    const int failing = -all[1];
    Outcome out{code, message};
    MPI_Bcast(&out.code, 1, MPI_INT, failing, MPI_COMM_WORLD);
    if (failing != 0) {
        if (state.rank == failing) {
            const int n = int(message.size());
            MPI_Send(&n, 1, MPI_INT, 0, 1, MPI_COMM_WORLD);
            MPI_Send(message.data(), n, MPI_CHAR, 0, 2, MPI_COMM_WORLD);
        } else if (state.rank == 0) {
            int n = 0;
            MPI_Recv(&n, 1, MPI_INT, failing, 1, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
            std::string text(std::size_t(std::max(0, n)), '\0');
            MPI_Recv(text.data(), n, MPI_CHAR, failing, 2, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
            out.message = "rank " + std::to_string(failing) + ": " + text;
        }
    }
    return out;
}

std::string host_name() {
    char name[MPI_MAX_PROCESSOR_NAME] = {};
    int n = 0;
    MPI_Get_processor_name(name, &n);
    return std::string(name, std::size_t(std::max(0, n)));
}

/// What each rank sends rank 0 about its share of the frame (doubles, for one MPI_Gather).
struct RankRecord {
    double tiles, busy_s, render_s, cpu_s, build_s, threads, isa, lanes, rays;
};
constexpr int record_doubles = int(sizeof(RankRecord) / sizeof(double));

/// Sums every rank's counters onto rank 0 (the integers exactly; the stage times as doubles).
void reduce_counters(RenderCounters& c) {
    int depth = int(c.bounces.size()), bounce_count = 0;
    MPI_Allreduce(&depth, &bounce_count, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    if (bounce_count == 0) return;
    c.at(bounce_count - 1);
    std::vector<std::uint64_t> counts;
    std::vector<double> times;
    for (const BounceStats& b : c.bounces) {
        counts.insert(counts.end(), {b.rays, b.shadow_rays, b.lanes_issued, b.lanes_live, b.lanes_uncompacted});
        times.insert(times.end(), {b.seconds_intersect, b.seconds_shade, b.seconds_shadow, b.seconds_compact});
    }
    std::vector<std::uint64_t> count_sum(counts.size());
    std::vector<double> time_sum(times.size());
    MPI_Reduce(counts.data(), count_sum.data(), int(counts.size()), MPI_UINT64_T, MPI_SUM, 0, MPI_COMM_WORLD);
    MPI_Reduce(times.data(), time_sum.data(), int(times.size()), MPI_DOUBLE, MPI_SUM, 0, MPI_COMM_WORLD);
    if (state.rank != 0) return;
    for (std::size_t d = 0; d < c.bounces.size(); ++d) {
        BounceStats& b = c.bounces[d];
        const std::uint64_t* n = count_sum.data() + 5 * d;
        const double* t = time_sum.data() + 4 * d;
        b.rays = n[0]; b.shadow_rays = n[1]; b.lanes_issued = n[2]; b.lanes_live = n[3]; b.lanes_uncompacted = n[4];
        b.seconds_intersect = t[0]; b.seconds_shade = t[1]; b.seconds_shadow = t[2]; b.seconds_compact = t[3];
    }
}

/// Rank 0 receives the pixels of every other rank's tiles (final floats: every sample of a
/// pixel was summed on one rank, so the pixel is already exact) and puts them in its image.
/// Returns the bytes received.
double gather_tiles(Image& image, const std::vector<int>& my_tiles, int tile_size) {
    const int width = image.width, height = image.height;
    const int tiles_x = (width + tile_size - 1) / tile_size;
    const auto for_each_row = [&](int tile, auto&& row) {
        const int x0 = (tile % tiles_x) * tile_size, y0 = (tile / tiles_x) * tile_size;
        const int w = std::min(tile_size, width - x0), h = std::min(tile_size, height - y0);
        for (int y = 0; y < h; ++y)
            row(image.rgb.data() + std::size_t(3) * (std::size_t(y0 + y) * std::size_t(width) + std::size_t(x0)),
                std::size_t(3) * std::size_t(w));
    };
    const bool root = state.rank == 0;
    std::vector<float> pixels;
    if (!root) {
        for (int t : my_tiles) for_each_row(t, [&](const float* p, std::size_t n) { pixels.insert(pixels.end(), p, p + n); });
    }
    const int counts_mine[2] = {root ? 0 : int(my_tiles.size()), int(pixels.size())};
    std::vector<int> counts(root ? std::size_t(2) * std::size_t(state.size) : 0);
    MPI_Gather(counts_mine, 2, MPI_INT, counts.data(), 2, MPI_INT, 0, MPI_COMM_WORLD);
    std::vector<int> tile_counts, tile_displs, pixel_counts, pixel_displs;
    std::vector<int> tiles;
    std::vector<float> received;
    if (root) {
        long long tile_total = 0, pixel_total = 0;
        for (int r = 0; r < state.size; ++r) {
            tile_counts.push_back(counts[std::size_t(2 * r)]);
            pixel_counts.push_back(counts[std::size_t(2 * r + 1)]);
            tile_displs.push_back(int(tile_total));
            pixel_displs.push_back(int(pixel_total));
            tile_total += tile_counts.back();
            pixel_total += pixel_counts.back();
        }
        tiles.resize(std::size_t(tile_total));
        received.resize(std::size_t(pixel_total));
    }
    MPI_Gatherv(my_tiles.data(), counts_mine[0], MPI_INT, tiles.data(), tile_counts.data(), tile_displs.data(), MPI_INT, 0,
                MPI_COMM_WORLD);
    MPI_Gatherv(pixels.data(), counts_mine[1], MPI_FLOAT, received.data(), pixel_counts.data(), pixel_displs.data(),
                MPI_FLOAT, 0, MPI_COMM_WORLD);
    if (!root) return 0;
    std::size_t at = 0;
    for (int t : tiles) {
        for_each_row(t, [&](float* p, std::size_t n) {
            std::copy_n(received.data() + at, n, p);
            at += n;
        });
    }
    return double(received.size() * sizeof(float) + tiles.size() * sizeof(int));
}

/// Builds this rank's kernel view of the scene, then agrees with every rank that all of them
/// are ready to render the same frame; throws the job's error otherwise. Everything that can
/// fail on one rank alone happens before the agreement.
SceneData build_and_agree(const Scene& scene, const RenderOptions& options) {
    SceneData data;
    Outcome local;
    try {
        data = host->make_scene_data(scene, std::max(1, options.threads));
    } catch (const Error& e) {
        local = {e.exit_code(), e.what()};
    } catch (const std::bad_alloc&) {
        local = {1, "out of memory"};
    } catch (const std::exception& e) {
        local = {1, e.what()};
    }
    const Outcome agreed = agree(local.code, local.message, local.code ? 0 : frame_fingerprint(scene, options));
    if (agreed.code != 0) {
        state.phase = Phase::setup_failed;
        throw Error(agreed.message, agreed.code);
    }
    return data;
}

/// The renderer's tile source on one rank: takes tiles from the shared counter, remembers which
/// ones this rank rendered and how long its threads spent on them.
class TileTaker {
public:
    TileTaker(MpiTileCounter& counter, int tiles, int threads, std::function<void(double)> progress)
        : counter_(counter), tiles_(tiles), started_(static_cast<std::size_t>(threads)),
          rendering_(static_cast<std::size_t>(threads), 0), progress_(std::move(progress)),
          dies_(kill_rank() == state.rank) {}

    /// The next tile for `thread` (>= the tile count when the frame is done).
    int next(int thread) {
        const auto t = std::size_t(thread);
        {
            const std::lock_guard<std::mutex> lock(mutex_);
            if (rendering_[t]) busy_s_ += seconds_between(started_[t], Clock::now());
            if (dies_ && !mine_.empty()) std::raise(SIGKILL);
        }
        const int tile = counter_.next();
        const std::lock_guard<std::mutex> lock(mutex_);
        rendering_[t] = tile < tiles_;
        started_[t] = Clock::now();
        if (tile < tiles_) {
            mine_.push_back(tile);
            if (progress_) progress_(double(tile) / double(tiles_));
        }
        return tile;
    }
    [[nodiscard]] const std::vector<int>& tiles() const { return mine_; }
    [[nodiscard]] double busy_seconds() const { return busy_s_; }

private:
    MpiTileCounter& counter_;
    int tiles_;
    std::mutex mutex_;
    std::vector<int> mine_;
    double busy_s_ = 0;
    std::vector<Clock::time_point> started_;
    std::vector<char> rendering_;  ///< per thread: whether it holds a tile since started_
    std::function<void(double)> progress_;
    bool dies_;
};

/// Every rank's record, on rank 0 (empty elsewhere).
std::vector<RankRecord> gather_records(const RankRecord& mine) {
    std::vector<RankRecord> records(state.rank == 0 ? std::size_t(state.size) : 0);
    MPI_Gather(&mine, record_doubles, MPI_DOUBLE, records.data(), record_doubles, MPI_DOUBLE, 0, MPI_COMM_WORLD);
    return records;
}

/// Every rank's host name, on rank 0 (empty elsewhere).
std::vector<std::string> gather_hosts() {
    const std::string host = host_name();
    std::vector<char> mine(MPI_MAX_PROCESSOR_NAME, '\0');
    std::copy_n(host.data(), std::min(host.size(), std::size_t(MPI_MAX_PROCESSOR_NAME - 1)), mine.data());
    std::vector<char> all(state.rank == 0 ? std::size_t(state.size) * MPI_MAX_PROCESSOR_NAME : 0);
    MPI_Gather(mine.data(), MPI_MAX_PROCESSOR_NAME, MPI_CHAR, all.data(), MPI_MAX_PROCESSOR_NAME, MPI_CHAR, 0,
               MPI_COMM_WORLD);
    std::vector<std::string> hosts;
    for (std::size_t r = 0; r < all.size() / MPI_MAX_PROCESSOR_NAME; ++r)
        hosts.emplace_back(all.data() + r * MPI_MAX_PROCESSOR_NAME);
    return hosts;
}

/// The per_rank array of --stats (docs/distributed.md); `frame_s` is the frame's wall time.
nlohmann::ordered_json per_rank_json(const std::vector<RankRecord>& records, const std::vector<std::string>& hosts,
                                     double frame_s) {
    nlohmann::ordered_json per_rank = nlohmann::ordered_json::array();
    for (std::size_t r = 0; r < records.size(); ++r) {
        const RankRecord& rec = records[r];
        nlohmann::ordered_json j;
        j["rank"] = r;
        j["host"] = hosts[r];
        j["isa"] = host->isa_name(simd::Isa(int(rec.isa)));
        j["lanes"] = int(rec.lanes);
        j["threads"] = int(rec.threads);
        j["tiles"] = std::uint64_t(rec.tiles);
        j["rays"] = std::uint64_t(rec.rays);
        j["time_s"] = {{"build", rec.build_s}, {"render", rec.render_s}, {"cpu", rec.cpu_s}};
        j["busy_s"] = rec.busy_s;
        // Thread-seconds of the frame not spent on a tile: waiting for tiles, for the other
        // ranks to finish, and for the gather.
        j["idle_s"] = std::max(0.0, rec.threads * frame_s - rec.busy_s);
        per_rank.push_back(j);
    }
    return per_rank;
}

void start() {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided);
    state.initialised = true;
    MPI_Comm_rank(MPI_COMM_WORLD, &state.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &state.size);
    state.phase = state.size > 1 ? Phase::setup : Phase::single;
    if (provided < MPI_THREAD_SERIALIZED) {
        if (state.rank == 0)
            std::fprintf(stderr, "raylanes: error: this MPI library does not allow calls from several threads "
                                 "(MPI_THREAD_SERIALIZED)\n");
        MPI_Abort(MPI_COMM_WORLD, 1);
    }
}

void finish() {
    if (!state.initialised) return;
    // A rank that ends well without rendering a frame (info, diff, --help) still meets the
    // agreement that a failing rank entered, so that neither waits forever.
    if (state.phase == Phase::setup) {
        const Outcome out = agree(0, "", 0);
        if (out.code != 0 && state.rank == 0) std::fprintf(stderr, "raylanes: error: %s\n", out.message.c_str());
    }
    MPI_Finalize();
}

int rank() { return state.rank; }

int on_error(int code, std::string& message, bool& print) {
    switch (state.phase) {
        case Phase::single:
        case Phase::done:  // rank 0 writing the outputs: every other rank has finished
            print = true;
            return code;
        case Phase::setup: {
            const Outcome out = agree(code, message, 0);
            state.phase = Phase::setup_failed;
            message = out.message;
            print = state.rank == 0;
            return out.code;
        }
        case Phase::setup_failed:
            print = state.rank == 0;
            return code;
        case Phase::rendering:
            std::fprintf(stderr, "raylanes: error: rank %d (%s): %s\n", state.rank, host_name().c_str(), message.c_str());
            std::fflush(stderr);
            MPI_Abort(MPI_COMM_WORLD, code);
            break;
    }
    print = false;
    return code;
}

Frame render_frame(const Scene& scene, const RenderOptions& options) {
    if (state.phase == Phase::single) return Frame{host->render(scene, options), nullptr};
    const SceneData data = build_and_agree(scene, options);
    state.phase = Phase::rendering;

    const int width = scene.camera.width, height = scene.camera.height, ts = options.tile_size;
    const int tiles = ((width + ts - 1) / ts) * ((height + ts - 1) / ts);
    const int threads = std::max(1, std::min(options.threads, tiles));
    Frame frame;
    {
        MpiTileCounter counter(MPI_COMM_WORLD);  // ends with a barrier: every rank starts now
        TileTaker taker(counter, tiles, threads, state.rank == 0 ? options.progress : nullptr);
        const auto t0 = Clock::now();
        const double cpu0 = process_cpu_seconds();
        RenderOptions o = options;
        o.prebuilt = &data;
        o.next_tile = [&](int thread) { return taker.next(thread); };
        o.progress = nullptr;  // the taker reports the whole frame's progress on rank 0
        frame.result = host->render(scene, o);
        frame.result.build_seconds = data.bvh.stats.build_seconds;
        std::uint64_t rays = 0;
        for (const BounceStats& b : frame.result.counters.bounces) rays += b.rays + b.shadow_rays;
        const RankRecord mine{double(taker.tiles().size()), taker.busy_seconds(), seconds_between(t0, Clock::now()),
                              process_cpu_seconds() - cpu0, frame.result.build_seconds, double(threads),
                              double(int(frame.result.isa)), double(frame.result.lanes), double(rays)};

        const auto t_gather = Clock::now();
        const double gathered_bytes = gather_tiles(frame.result.image, taker.tiles(), ts);
        reduce_counters(frame.result.counters);
        const std::vector<RankRecord> records = gather_records(mine);
        const std::vector<std::string> hosts = gather_hosts();
        const auto t_end = Clock::now();
        frame.result.seconds = seconds_between(t0, t_end);

        if (state.rank == 0) {
            frame.distributed["ranks"] = state.size;
            frame.distributed["tile_size"] = ts;
            frame.distributed["tiles"] = tiles;
            frame.distributed["dispatch"] = "MPI_Fetch_and_op";
            frame.distributed["gather"] = {{"seconds", seconds_between(t_gather, t_end)},
                                           {"bytes", std::uint64_t(gathered_bytes)}};
            frame.distributed["per_rank"] = per_rank_json(records, hosts, frame.result.seconds);
        } else {
            frame.result.image = Image{};
        }
    }
    state.phase = Phase::done;
    return frame;
}

const DistributedModule module_table{start, finish, rank, render_frame, on_error};

}  // namespace
}  // namespace rt::app

extern "C" __attribute__((visibility("default"))) const rt::app::DistributedModule* rt_distributed_module(
    const rt::app::DistributedHost* host, int version) {
    if (version != rt::app::distributed_module_version || host == nullptr) return nullptr;
    rt::app::host = host;
    return &rt::app::module_table;
}
