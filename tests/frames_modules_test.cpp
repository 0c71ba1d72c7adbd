// Whole-frame fixed costs, session 6: OpenEXR and MPI opened as modules only when a run needs them,
// the same errors without the modules, and the PNG encoder on the process's kept threads.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "core/worker_pool.h"
#include "image/exr.h"
#include "image/png.h"
#include "test_util.h"

namespace fs = std::filesystem;

namespace {

const std::string small_scene = std::string(RT_SOURCE_DIR) + "/tests/data/frames/small_frame.json";

/// Whether the dynamic loader opened a shared object whose name or path contains `library` in
/// one run (LD_DEBUG=files: one "file=NAME [0];  needed by ..." or "file=PATH [0];  dynamically
/// loaded by ..." line per object, on stderr).
bool loaded(const rt::test::CliRun& run, const std::string& library) {
    for (std::size_t at = run.err.find("file="); at != std::string::npos; at = run.err.find("file=", at + 1)) {
        const std::size_t end = run.err.find_first_of(" \n", at);
        if (run.err.substr(at, end - at).find(library) != std::string::npos) return true;
    }
    return false;
}

}  // namespace

TEST_CASE("a render that writes no .exr and runs under no mpirun loads neither OpenEXR nor MPI", "[frames][cli]") {
    const fs::path dir = rt::test::scratch_dir("frames_modules_lazy");
    const auto version = rt::test::run_raylanes("--version", dir, "LD_DEBUG=files");
    REQUIRE(version.exit_code == 0);
    CHECK(loaded(version, "libc.so"));  // the check sees the loader's lines at all
    CHECK_FALSE(loaded(version, "libmpi"));
    CHECK_FALSE(loaded(version, "libOpenEXR"));
    const auto png = rt::test::run_raylanes("render '" + small_scene + "' --width 64 --height 48 -o a.png --quiet", dir,
                                            "LD_DEBUG=files");
    REQUIRE(png.exit_code == 0);
    CHECK(fs::exists(dir / "a.png"));
    CHECK_FALSE(loaded(png, "libmpi"));
    CHECK_FALSE(loaded(png, "libOpenEXR"));
    CHECK_FALSE(loaded(png, "raylanes_"));
    if (!rt::exr_supported()) {
        WARN("built without OpenEXR: the .exr half is not run");
        return;
    }
    const auto exr = rt::test::run_raylanes("render '" + small_scene + "' --width 64 --height 48 -o a.exr --quiet", dir,
                                            "LD_DEBUG=files");
    REQUIRE(exr.exit_code == 0);
    CHECK(fs::file_size(dir / "a.exr") > 0);
    CHECK(loaded(exr, "libOpenEXR"));
    CHECK(loaded(exr, "raylanes_exr.so"));
    CHECK_FALSE(loaded(exr, "libmpi"));
}

TEST_CASE("without its modules beside it raylanes refuses .exr and mpirun ranks with one line and exit 2 and writes no file",
          "[frames][cli]") {
    const fs::path dir = rt::test::scratch_dir("frames_modules_missing");
    const fs::path alone = dir / "bin" / "raylanes";
    fs::create_directories(alone.parent_path());
    fs::copy_file(rt::test::raylanes_exe(), alone);
    std::string exe = "'";  // appended piecewise: GCC 12's -Wrestrict misfires on "'" + std::string
    exe += alone.string();
    exe += "' </dev/null ";
    const std::string args = "render '" + small_scene + "' --width 64 --height 48 --quiet";

    const auto png = rt::test::run_in(dir, exe + args + " -o a.png");
    CHECK(png.exit_code == 0);
    CHECK(fs::exists(dir / "a.png"));

    const auto exr = rt::test::run_in(dir, exe + args + " -o a.exr");
    CHECK(exr.exit_code == 2);
    CHECK(exr.err.rfind("raylanes: error: a.exr: ", 0) == 0);
    CHECK(exr.err.find("no OpenEXR support (.exr)") != std::string::npos);
    CHECK(std::count(exr.err.begin(), exr.err.end(), '\n') == 1);
    CHECK_FALSE(fs::exists(dir / "a.exr"));

    // What mpirun -n 2 puts in each rank's environment; this process is rank 0 of 2.
    const auto ranks = rt::test::run_in(dir, exe + args + " -o b.png", "OMPI_COMM_WORLD_SIZE=2 OMPI_COMM_WORLD_RANK=0");
    CHECK(ranks.exit_code == 2);
    CHECK(ranks.err.rfind("raylanes: error: started as several MPI ranks, but ", 0) == 0);
    CHECK(std::count(ranks.err.begin(), ranks.err.end(), '\n') == 1);
    CHECK_FALSE(fs::exists(dir / "b.png"));
}

TEST_CASE("PNGs encoded on the kept threads are the same bytes also when several threads encode at once", "[frames][image]") {
    const int width = 97, height = 301;  // five bands of 64 rows, the last one short
    std::vector<std::uint8_t> rgb(std::size_t(width) * height * 3);
    for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = std::uint8_t((i * 7 + i / 291) & 0xff);
    const std::vector<std::uint8_t> first = rt::encode_png_rgb8(rgb.data(), width, height);
    REQUIRE(first.size() > 8);
    CHECK(rt::encode_png_rgb8(rgb.data(), width, height) == first);
    std::vector<std::vector<std::uint8_t>> each(3);
    {
        std::vector<std::thread> threads;
        for (auto& out : each) threads.emplace_back([&] { out = rt::encode_png_rgb8(rgb.data(), width, height); });
        for (auto& t : threads) t.join();
    }
    for (const auto& out : each) CHECK(out == first);
    for (int threads : {1, 2, 3, 8}) {
        INFO("threads " << threads);
        CHECK(rt::encode_png_rgb8(rgb.data(), width, height, threads) == first);
    }
}

TEST_CASE("the kept threads run every job index once and a busy pool gives a caller threads of its own",
          "[frames]") {
    std::vector<int> runs(4, 0);
    rt::worker_pool().run(4, [&](int i) { ++runs[std::size_t(i)]; });
    CHECK(runs == std::vector<int>{1, 1, 1, 1});
    // A job that asks for threads itself finds the pool busy: its inner jobs still all run.
    std::vector<std::vector<int>> inner(2, std::vector<int>(3, 0));
    rt::worker_pool().run(2, [&](int i) { rt::worker_pool().run(3, [&](int j) { ++inner[std::size_t(i)][std::size_t(j)]; }); });
    CHECK(inner[0] == std::vector<int>{1, 1, 1});
    CHECK(inner[1] == std::vector<int>{1, 1, 1});
}

TEST_CASE("a PNG encoded with threads 1 is compressed on the calling thread alone", "[frames][image]") {
    const int width = 40, height = 640;  // ten bands
    std::mutex lock;
    std::set<std::thread::id> seen;
    const rt::Rgb8Rows rows = [&](int row0, int count, std::uint8_t* out) {
        {
            const std::lock_guard<std::mutex> hold(lock);
            seen.insert(std::this_thread::get_id());
        }
        for (int i = 0; i < count * width * 3; ++i) out[i] = std::uint8_t(row0 + i);
    };
    const std::vector<std::uint8_t> one = rt::encode_png_rows(width, height, rows, 1);
    CHECK(seen == std::set<std::thread::id>{std::this_thread::get_id()});
    seen.clear();
    CHECK(rt::encode_png_rows(width, height, rows, 2) == one);
    CHECK(seen.size() <= 2);
    CHECK(seen.count(std::this_thread::get_id()) <= 1);
}
