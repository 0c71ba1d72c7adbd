// Untrusted input files (core/input_file.h): regular files only, never a hang on a FIFO, a size limit.
#include <catch2/catch.hpp>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/input_file.h"
#include "image/image.h"
#include "scene/load.h"
#include "test_util.h"

namespace fs = std::filesystem;

namespace {

using rt::test::scratch_dir;

/// Restores the process-wide limit when a test case ends.
struct LimitGuard {
    std::uint64_t saved = rt::max_input_bytes();
    ~LimitGuard() { rt::set_max_input_bytes(saved); }
};

}  // namespace

TEST_CASE("read_input_file reads a regular file whole, and through a symbolic link", "[input]") {
    const fs::path dir = scratch_dir("input_regular");
    std::ofstream(dir / "a.txt", std::ios::binary) << std::string("abc\0def", 7);
    fs::create_symlink(dir / "a.txt", dir / "link.txt");
    CHECK(rt::read_input_file((dir / "a.txt").string(), "scene file") == std::string("abc\0def", 7));
    CHECK(rt::read_input_file((dir / "link.txt").string(), "scene file") == std::string("abc\0def", 7));
    std::ofstream(dir / "empty.txt");
    CHECK(rt::read_input_file((dir / "empty.txt").string(), "scene file").empty());
}

TEST_CASE("read_input_file refuses folders, FIFOs and devices without blocking", "[input]") {
    const fs::path dir = scratch_dir("input_special");
    const std::string fifo = (dir / "pipe.json").string();
    REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
    // A FIFO with no writer: a blocking open would wait forever; this must return at once.
    REQUIRE_THROWS_WITH(rt::read_input_file(fifo, "scene file"), fifo + ": cannot read scene file: Not a regular file");
    REQUIRE_THROWS_WITH(rt::read_input_file("/dev/zero", "mesh file"),
                        "/dev/zero: cannot read mesh file: Not a regular file");
    REQUIRE_THROWS_WITH(rt::read_input_file(dir.string(), "image"), dir.string() + ": cannot read image: Is a directory");
    std::string text, reason;
    CHECK_FALSE(rt::try_read_input_file("/dev/null", text, reason));
    CHECK(reason == "Not a regular file");
    try {
        (void)rt::read_input_file(fifo, "scene file");
    } catch (const rt::Error& e) {
        CHECK(e.exit_code() == 2);
    }
}

TEST_CASE("read_input_file enforces the size limit, and the limit can be raised", "[input]") {
    const LimitGuard guard;
    const fs::path dir = scratch_dir("input_limit");
    const std::string path = (dir / "big.json").string();
    std::ofstream(path, std::ios::binary) << std::string(1000, ' ');
    rt::set_max_input_bytes(999);
    REQUIRE_THROWS_WITH(rt::read_input_file(path, "scene file"),
                        path + ": cannot read scene file: larger than the input limit of 999 bytes "
                               "(raise it with --max-input-size)");
    rt::set_max_input_bytes(1000);
    CHECK(rt::read_input_file(path, "scene file").size() == 1000);
    // The same limit guards the scene loader and the image reader.
    rt::set_max_input_bytes(10);
    REQUIRE_THROWS_WITH(rt::load_scene_file(path), Catch::Contains("larger than the input limit of 10 bytes"));
    REQUIRE_THROWS_WITH(rt::read_image(path, nullptr), Catch::Contains("larger than the input limit of 10 bytes"));
}

TEST_CASE("raylanes takes --max-input-size with every command and refuses special files with exit 2", "[input][cli]") {
    const fs::path dir = scratch_dir("input_cli");
    std::ofstream(dir / "s.json") << R"({"camera": 1})";
    // The exit code and the first line of stderr.
    const auto run = [&](const std::string& args) {
        const rt::test::CliRun r = rt::test::run_raylanes(args, dir, "timeout 20");
        return std::make_pair(r.exit_code, r.err.substr(0, r.err.find('\n')));
    };
    auto [code, err] = run("render s.json --max-input-size 5 -o a.png");
    CHECK(code == 2);
    CHECK(err == "raylanes: error: s.json: cannot read scene file: larger than the input limit of 5 bytes "
                 "(raise it with --max-input-size)");
    std::tie(code, err) = run("info --max-input-size=1K s.json");
    CHECK(code == 2);
    CHECK(err.find("s.json:1:1:") != std::string::npos);   // read, then refused by the loader
    std::tie(code, err) = run("render s.json --max-input-size 0");
    CHECK(code == 2);
    CHECK(err == "raylanes: error: --max-input-size: expected an integer in 1..1099511627776, got '0'");
    std::tie(code, err) = run("diff /dev/zero s.json");
    CHECK(code == 2);
    CHECK(err == "raylanes: error: /dev/zero: cannot read image: Not a regular file");
    REQUIRE(::mkfifo((dir / "fifo.json").c_str(), 0600) == 0);
    std::tie(code, err) = run("render fifo.json -o a.png");
    CHECK(code == 2);
    CHECK(err == "raylanes: error: fifo.json: cannot read scene file: Not a regular file");
    CHECK_FALSE(fs::exists(dir / "a.png"));
}
