// Whole frames: the 8-bit image made in the rendering threads, per-thread times, the kept worker
// threads, writing 8-bit pixels straight to PNG/PPM, and the CLI's time and thread figures.
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/error.h"
#include "core/frame_memory.h"
#include "core/worker_pool.h"
#include "image/atomic_file.h"
#include "image/image.h"
#include "render/renderer.h"
#include "scene/load.h"
#include "simd/isa.h"

namespace fs = std::filesystem;

namespace {

/// scenes/assignment/07_dielectric.json (mirror, glass, 72 triangles) at `width` x `height`, 1 spp.
rt::Scene small_scene(int width, int height, rt::Tonemap tonemap) {
    rt::Scene scene = rt::load_scene_file(std::string(RT_SOURCE_DIR) + "/scenes/assignment/07_dielectric.json");
    scene.camera.width = width;
    scene.camera.height = height;
    scene.render.samples = 1;
    scene.render.tonemap = tonemap;
    return scene;
}

rt::RenderOptions options_for(rt::Mode mode, int threads) {
    rt::RenderOptions o;
    o.mode = mode;
    o.isa = mode == rt::Mode::scalar ? rt::simd::Isa::scalar : rt::simd::best_isa();
    o.threads = threads;
    return o;
}

std::vector<std::uint8_t> bytes_of(const rt::Rgb8Vector& v) { return {v.begin(), v.end()}; }

fs::path scratch(const std::string& name) {
    const fs::path dir = fs::path(RT_TEST_TMP) / ("frames_" + name);
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

std::string file_bytes(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

struct Run {
    int exit_code;
    std::string out, err;
};

Run raylanes(const std::string& args, const fs::path& dir) {
    const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
    const std::string cmd = "cd '" + dir.string() + "' && '" RT_RAYLANES_EXE "' " + args + " >'" + out.string() +
                            "' 2>'" + err.string() + "'";
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, file_bytes(out), file_bytes(err)};
}

}  // namespace

TEST_CASE("the 8-bit image made while rendering is to_8bit of the film, in every mode and thread count", "[frames]") {
    for (const rt::Tonemap tonemap : {rt::Tonemap::clamp, rt::Tonemap::srgb}) {
        const rt::Scene scene = small_scene(75, 41, tonemap);  // partial tiles on the right and bottom
        for (const rt::Mode mode : {rt::Mode::scalar, rt::Mode::packet, rt::Mode::wavefront}) {
            for (const int threads : {1, 2, 3}) {
                INFO("tonemap " << int(tonemap) << ", mode " << rt::mode_name(mode) << ", threads " << threads);
                rt::RenderOptions o = options_for(mode, threads);
                const rt::RenderResult plain = rt::render(scene, o);
                CHECK(plain.rgb8.empty());
                o.rgb8 = tonemap;
                const rt::RenderResult with = rt::render(scene, o);
                REQUIRE(with.rgb8.size() == std::size_t(75 * 41 * 3));
                CHECK(with.image.rgb == plain.image.rgb);
                CHECK(bytes_of(with.rgb8) == rt::to_8bit(plain.image, tonemap));
            }
        }
    }
}

TEST_CASE("without the float image a render makes the same 8-bit image and no float pixels", "[frames]") {
    const rt::Scene scene = small_scene(75, 41, rt::Tonemap::srgb);
    for (const rt::Mode mode : {rt::Mode::scalar, rt::Mode::packet, rt::Mode::wavefront}) {
        for (const int threads : {1, 2}) {
            INFO("mode " << rt::mode_name(mode) << ", threads " << threads);
            rt::RenderOptions o = options_for(mode, threads);
            o.rgb8 = rt::Tonemap::srgb;
            const rt::RenderResult full = rt::render(scene, o);
            REQUIRE(full.image.rgb.size() == std::size_t(75 * 41 * 3));
            o.float_image = false;
            const rt::RenderResult lean = rt::render(scene, o);
            CHECK(lean.image.rgb.empty());
            CHECK(lean.image.width == 75);
            CHECK(lean.image.height == 41);
            CHECK(bytes_of(lean.rgb8) == bytes_of(full.rgb8));
        }
    }
    // Tiles handed out from outside (an MPI rank) make no 8-bit image: the float image is made.
    rt::RenderOptions o = options_for(rt::Mode::wavefront, 1);
    o.rgb8 = rt::Tonemap::srgb;
    o.float_image = false;
    int next = 0;
    o.next_tile = [&](int) { return next++; };
    const rt::RenderResult ranked = rt::render(scene, o);
    CHECK(ranked.rgb8.empty());
    CHECK(ranked.image.rgb == rt::render(scene, options_for(rt::Mode::wavefront, 1)).image.rgb);
}

TEST_CASE("render -o a.png writes without the float image the bytes encode_image writes from it", "[frames][cli]") {
    const fs::path dir = scratch("lean_png");
    const std::string file = std::string(RT_SOURCE_DIR) + "/scenes/assignment/07_dielectric.json";
    for (const char* threads : {"1", "2"}) {
        INFO("threads " << threads);
        const Run r = raylanes("render '" + file + "' --width 75 --height 41 --samples 1 --threads " + threads + " -o a.png --quiet", dir);
        INFO(r.err);
        REQUIRE(r.exit_code == 0);
        const rt::Scene scene = small_scene(75, 41, rt::load_scene_file(file).render.tonemap);
        const std::vector<std::uint8_t> expected =
            rt::encode_image("a.png", rt::render(scene, options_for(rt::Mode::wavefront, 1)).image, scene.render.tonemap);
        CHECK(file_bytes(dir / "a.png") == std::string(expected.begin(), expected.end()));
    }
}

TEST_CASE("frame memory: blocks from 256 KiB up are whole 2 MiB pages, and freed ones are kept for the next frame",
          "[frames]") {
    constexpr std::size_t kib = 1024, mib = 1024 * kib;
    CHECK(rt::frame_block_size(1000) == 1000);
    CHECK(rt::frame_block_size(256 * kib - 1) == 256 * kib - 1);
    CHECK(rt::frame_block_size(256 * kib) == 2 * mib);
    CHECK(rt::frame_block_size(2 * mib) == 2 * mib);
    CHECK(rt::frame_block_size(2 * mib + 1) == 4 * mib);
    CHECK(rt::frame_block_size(37 * mib) == 38 * mib);

    // A freed block of a size no other test uses comes back for the next request of that size.
    void* a = rt::frame_allocate(37 * mib);
    CHECK(reinterpret_cast<std::uintptr_t>(a) % (2 * mib) == 0);
    static_cast<char*>(a)[37 * mib - 1] = 1;  // all of it is there
    rt::frame_release(a, 37 * mib);
    void* again = rt::frame_allocate(37 * mib + 5);  // rounds to the same 38 MiB
    CHECK(again == a);
    rt::frame_release(again, 37 * mib + 5);

    // Small blocks are not kept.
    const int held = rt::frame_blocks_held();
    rt::frame_release(rt::frame_allocate(1000), 1000);
    CHECK(rt::frame_blocks_held() == held);

    // At most frame_blocks_kept blocks: six freed, four kept, the last four.
    std::vector<void*> six;
    for (int i = 0; i < 6; ++i) six.push_back(rt::frame_allocate(41 * mib));
    for (void* p : six) rt::frame_release(p, 41 * mib);
    CHECK(rt::frame_blocks_held() == rt::frame_blocks_kept);
    std::vector<void*> back;
    for (int i = 0; i < 4; ++i) back.push_back(rt::frame_allocate(41 * mib));
    for (int i = 0; i < 4; ++i) CHECK(std::find(back.begin(), back.end(), six[std::size_t(2 + i)]) != back.end());
    for (void* p : back) rt::frame_release(p, 41 * mib);

    // At most frame_bytes_kept (256 MiB): of two 200 MiB blocks the later is kept; 300 MiB never is.
    void* big1 = rt::frame_allocate(200 * mib);
    void* big2 = rt::frame_allocate(200 * mib);
    rt::frame_release(big1, 200 * mib);
    rt::frame_release(big2, 200 * mib);
    CHECK(rt::frame_blocks_held() == 1);
    void* big3 = rt::frame_allocate(200 * mib);
    CHECK(big3 == big2);
    rt::frame_release(big3, 200 * mib);
    rt::frame_release(rt::frame_allocate(300 * mib), 300 * mib);
    CHECK(rt::frame_blocks_held() == 1);
}

TEST_CASE("prepare wakes the kept threads for the run that follows, and a busy pool ignores it", "[frames]") {
    for (const int count : {2, 3, 2, 4}) {
        INFO("count " << count);
        rt::worker_pool().prepare(count);
        std::vector<int> runs(std::size_t(count), 0);
        rt::worker_pool().run(count, [&](int i) { ++runs[std::size_t(i)]; });
        CHECK(runs == std::vector<int>(std::size_t(count), 1));
    }
    // One job: it runs on the caller.
    std::vector<std::thread::id> ran;
    rt::worker_pool().run(1, [&](int i) {
        CHECK(i == 0);
        ran.push_back(std::this_thread::get_id());
    });
    CHECK(ran == std::vector<std::thread::id>{std::this_thread::get_id()});
    // From inside a job the pool is busy: prepare does nothing, the inner run starts its own threads.
    std::vector<int> inner(3, 0);
    rt::worker_pool().run(1, [&](int) {
        rt::worker_pool().prepare(3);
        rt::worker_pool().run(3, [&](int j) { ++inner[std::size_t(j)]; });
    });
    CHECK(inner == std::vector<int>{1, 1, 1});
}

TEST_CASE("with a window, pixels outside it stay 0 in the film and the 8-bit image", "[frames]") {
    const rt::Scene scene = small_scene(64, 48, rt::Tonemap::clamp);
    rt::RenderOptions o = options_for(rt::Mode::wavefront, 2);
    const rt::RenderResult full = rt::render(scene, o);
    o.window = rt::PixelWindow{20, 18, 37, 30};
    o.rgb8 = rt::Tonemap::clamp;
    const rt::RenderResult part = rt::render(scene, o);
    REQUIRE(part.rgb8.size() == part.image.rgb.size());
    const int ts = o.tile_size;
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 64; ++x) {
            // Rendered: the tiles that overlap the window.
            const bool rendered = x / ts * ts < 37 && x / ts * ts + ts > 20 && y / ts * ts < 30 && y / ts * ts + ts > 18;
            for (int c = 0; c < 3; ++c) {
                const std::size_t i = std::size_t(3 * (y * 64 + x) + c);
                INFO("pixel " << x << "," << y);
                CHECK(part.image.rgb[i] == (rendered ? full.image.rgb[i] : 0.f));
                CHECK(part.rgb8[i] == (rendered ? rt::tonemap_byte(full.image.rgb[i], rt::Tonemap::clamp) : 0));
            }
        }
}

TEST_CASE("every rendering thread reports its tiles, busy and CPU time", "[frames]") {
    const rt::Scene scene = small_scene(100, 70, rt::Tonemap::clamp);
    const int tiles = ((100 + 15) / 16) * ((70 + 15) / 16);
    for (const int threads : {1, 2, 4}) {
        INFO("threads " << threads);
        const rt::RenderResult r = rt::render(scene, options_for(rt::Mode::wavefront, threads));
        REQUIRE(r.thread_times.size() == std::size_t(threads));
        int rendered = 0;
        for (const rt::ThreadTime& t : r.thread_times) {
            rendered += t.tiles;
            CHECK(t.busy_seconds >= 0);
            CHECK(t.busy_seconds <= r.seconds);
            CHECK(t.cpu_seconds >= 0);
            if (t.tiles > 0) CHECK(t.busy_seconds > 0);
        }
        CHECK(rendered == tiles);
    }
}

TEST_CASE("renders on the kept threads give the same image, one after another and from two threads at once",
          "[frames]") {
    const rt::Scene scene = small_scene(90, 60, rt::Tonemap::srgb);
    const rt::RenderResult reference = rt::render(scene, options_for(rt::Mode::wavefront, 1));
    for (const int threads : {2, 5, 3, 2, 1, 4}) {
        INFO("threads " << threads);
        const rt::RenderResult r = rt::render(scene, options_for(rt::Mode::wavefront, threads));
        CHECK(r.image.rgb == reference.image.rgb);
    }
    // Two renders at once: one uses the kept threads, the other starts its own.
    rt::RenderResult a, b;
    std::thread other([&] { a = rt::render(scene, options_for(rt::Mode::packet, 3)); });
    b = rt::render(scene, options_for(rt::Mode::wavefront, 2));
    other.join();
    CHECK(a.image.rgb == reference.image.rgb);
    CHECK(b.image.rgb == reference.image.rgb);
}

TEST_CASE("PNG and PPM staged from 8-bit pixels are the bytes encode_image writes", "[frames]") {
    const fs::path dir = scratch("stage");
    const rt::Scene scene = small_scene(70, 50, rt::Tonemap::srgb);
    rt::RenderOptions o = options_for(rt::Mode::wavefront, 2);
    o.rgb8 = rt::Tonemap::srgb;
    const rt::RenderResult r = rt::render(scene, o);
    for (const char* name : {"a.png", "a.ppm"}) {
        INFO(name);
        const fs::path path = dir / name;
        CHECK(rt::is_8bit_format(path.string()));
        rt::OutputSet outputs;
        rt::stage_image_rgb8(outputs, path.string(), 70, 50, r.rgb8.data());
        outputs.commit();
        const std::vector<std::uint8_t> expected = rt::encode_image(path.string(), r.image, rt::Tonemap::srgb);
        CHECK(file_bytes(path) == std::string(expected.begin(), expected.end()));
    }
    CHECK_FALSE(rt::is_8bit_format("a.hdr"));
    CHECK_FALSE(rt::is_8bit_format("a.EXR"));
    CHECK(rt::is_8bit_format("a.PNG"));
    rt::OutputSet outputs;
    try {
        rt::stage_image_rgb8(outputs, (dir / "a.hdr").string(), 70, 50, r.rgb8.data());
        FAIL("an HDR file was staged from 8-bit pixels");
    } catch (const rt::Error& e) {
        CHECK(e.exit_code() == 2);
    }
    try {
        rt::stage_image_rgb8(outputs, (dir / "b.png").string(), 0, 50, r.rgb8.data());
        FAIL("an empty image was staged");
    } catch (const rt::Error& e) {
        CHECK(e.exit_code() == 1);
    }
    CHECK_FALSE(fs::exists(dir / "a.hdr"));
    CHECK_FALSE(fs::exists(dir / "b.png"));
}

TEST_CASE("render --stats: per-thread tiles and times, thread utilisation, elapsed time", "[frames][cli]") {
    const fs::path dir = scratch("stats");
    const std::string scene = std::string(RT_SOURCE_DIR) + "/scenes/assignment/07_dielectric.json";
    const Run r = raylanes("render '" + scene + "' --width 96 --height 64 --samples 1 --threads 2 -o a.ppm --quiet --stats -", dir);
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const nlohmann::json s = nlohmann::json::parse(r.out);
    const auto& threads = s["per_thread"];
    REQUIRE(threads.size() == 2);
    int tiles = 0;
    for (const auto& t : threads) {
        tiles += t["tiles"].get<int>();
        CHECK(t["in_tiles_s"].get<double>() >= 0);
        CHECK(t["in_tiles_s"].get<double>() <= s["time_s"]["render"].get<double>());
        CHECK(t["cpu_s"].get<double>() >= 0);
    }
    CHECK(tiles == 6 * 4);
    CHECK(s["thread_utilization"].get<double>() > 0);
    CHECK(s["thread_utilization"].get<double>() <= 1);
    const auto& t = s["time_s"];
    CHECK(t["elapsed"].get<double>() >= t["load"].get<double>() + t["build"].get<double>() +
                                            t["render"].get<double>() + t["write"].get<double>());
    // The PPM from two threads and the PNG from one hold the same pixels.
    REQUIRE(raylanes("render '" + scene + "' --width 96 --height 64 --samples 1 --threads 1 -o b.png --quiet", dir).exit_code == 0);
    const Run d = raylanes("diff a.ppm b.png", dir);
    CHECK(d.exit_code == 0);
    CHECK(d.out.find("differing pixels: 0 of 6144") != std::string::npos);
    // --summary shows the threads' line.
    const Run sum = raylanes("render '" + scene + "' --width 96 --height 64 --samples 1 --threads 2 -o c.png --quiet --summary", dir);
    CHECK(sum.exit_code == 0);
    CHECK(sum.err.find("threads: ") != std::string::npos);
    CHECK(sum.err.find("% busy (") != std::string::npos);
}
