// Safe outputs (docs/security.md, Outputs): exclusive temp files, all-or-nothing commits, refused destinations, signals, stdout errors.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/inotify.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/error.h"
#include "image/atomic_file.h"
#include "test_util.h"

extern char** environ;

namespace fs = std::filesystem;

namespace {

using rt::test::CliRun;
using rt::test::file_bytes;
using rt::test::raylanes_exe;
using rt::test::run_raylanes;
using rt::test::scratch_dir;
using rt::test::write_file;

std::vector<std::string> entries(const fs::path& folder) {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(folder)) names.push_back(entry.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

/// Names in `folder` that start with '.': temporary files left behind.
std::vector<std::string> hidden_entries(const fs::path& folder) {
    std::vector<std::string> names = entries(folder);
    names.erase(std::remove_if(names.begin(), names.end(), [](const std::string& n) { return n[0] != '.'; }),
                names.end());
    return names;
}

template <class F>
std::optional<rt::Error> error_of(F&& f) {
    try {
        f();
    } catch (const rt::Error& e) {
        return e;
    }
    return std::nullopt;
}

mode_t mode_of(const fs::path& p) {
    struct stat info {};
    REQUIRE(::lstat(p.c_str(), &info) == 0);
    return info.st_mode;
}

/// An 8x8 flat scene: renders in milliseconds; its PPM is 203 bytes, its stats about 700.
const char* tiny_scene = R"({
  "camera": { "eye": [0, 0, 4], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_y": 45, "width": 8, "height": 8 },
  "render": { "samples": 1, "sampler": "center", "max_depth": 2, "background": [0.2, 0.3, 0.4],
              "ambient": [0.1, 0.1, 0.1], "shading": "flat" },
  "materials": { "red": { "type": "phong", "ka": [0.5, 0, 0], "kd": [0.8, 0.1, 0.1], "ks": [0, 0, 0], "shininess": 1 } },
  "objects": [ { "type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "red" } ]
})";

/// A folder holding s.json (the tiny scene) and keep.ppm ("old bytes").
fs::path scene_folder(const std::string& name) {
    const fs::path dir = scratch_dir("output_safety_" + name);
    write_file(dir / "s.json", tiny_scene);
    write_file(dir / "keep.ppm", "old bytes");
    return dir;
}

const std::vector<std::string> untouched = {"keep.ppm", "s.json"};

}  // namespace

// ---- The writer itself.

TEST_CASE("a staged file is an exclusive hidden temp beside its destination until commit", "[output]") {
    const fs::path dir = scratch_dir("output_safety_stage");
    const fs::path dest = dir / "a.txt";
    write_file(dest, "old");
    rt::OutputSet outputs;
    rt::StagedFile& file = outputs.add(dest.string());
    const fs::path temp = file.temp_path();
    CHECK(temp.parent_path() == dir);
    CHECK(temp.filename().string().rfind(".a.txt.", 0) == 0);
    CHECK(temp.filename().string().size() == std::string(".a.txt.").size() + 12);
    file.write(std::string_view("new contents"));
    CHECK(file_bytes(dest) == "old");
    CHECK(fs::is_regular_file(fs::symlink_status(temp)));
    outputs.commit();
    CHECK(file_bytes(dest) == "new contents");
    CHECK(entries(dir) == std::vector<std::string>{"a.txt"});
}

TEST_CASE("two staged files for one destination get different temp names", "[output]") {
    const fs::path dir = scratch_dir("output_safety_names");
    rt::StagedFile a((dir / "x.json").string()), b((dir / "x.json").string());
    CHECK(a.temp_path() != b.temp_path());
    CHECK(hidden_entries(dir).size() == 2);
    a.abandon();
    b.abandon();
    CHECK(entries(dir).empty());
}

TEST_CASE("an output set commits nothing unless committed, and refuses one file named twice", "[output]") {
    const fs::path dir = scratch_dir("output_safety_set");
    write_file(dir / "a.txt", "old a");
    {
        rt::OutputSet outputs;
        outputs.stage((dir / "a.txt").string(), std::string_view("new a"));
        outputs.stage((dir / "b.txt").string(), std::string_view("new b"));
        const auto twice = error_of([&] { outputs.add((dir / "sub" / ".." / "b.txt").string()); });
        REQUIRE(twice);
        CHECK(twice->exit_code() == 2);
        CHECK(outputs.size() == 2);
    }  // destroyed without commit
    CHECK(entries(dir) == std::vector<std::string>{"a.txt"});
    CHECK(file_bytes(dir / "a.txt") == "old a");
}

TEST_CASE("commit checks every destination before renaming any", "[output]") {
    const fs::path dir = scratch_dir("output_safety_precheck");
    write_file(dir / "a.txt", "old a");
    rt::OutputSet outputs;
    outputs.stage((dir / "a.txt").string(), std::string_view("new a"));
    outputs.stage((dir / "b.txt").string(), std::string_view("new b"));
    fs::create_directory(dir / "b.txt");  // the second destination turns into a folder meanwhile
    const auto error = error_of([&] { outputs.commit(); });
    REQUIRE(error);
    CHECK(error->exit_code() == 1);
    CHECK_THAT(error->what(), Catch::StartsWith((dir / "b.txt").string() + ": cannot write: "));
    CHECK(file_bytes(dir / "a.txt") == "old a");
    CHECK(entries(dir) == std::vector<std::string>{"a.txt", "b.txt"});
}

TEST_CASE("a write that fails midway removes every temp and leaves destinations untouched", "[output]") {
    const fs::path dir = scratch_dir("output_safety_midway");
    write_file(dir / "a.txt", "old a");
    write_file(dir / "b.bin", "old b");
    // A file-size limit makes write(2) fail with EFBIG (SIGXFSZ ignored) after 4 KiB.
    struct rlimit old_limit {};
    REQUIRE(::getrlimit(RLIMIT_FSIZE, &old_limit) == 0);
    struct sigaction ignore {}, old_action {};
    ignore.sa_handler = SIG_IGN;
    REQUIRE(::sigaction(SIGXFSZ, &ignore, &old_action) == 0);
    struct rlimit small = old_limit;
    small.rlim_cur = 4096;
    REQUIRE(::setrlimit(RLIMIT_FSIZE, &small) == 0);
    std::optional<rt::Error> error;
    {
        rt::OutputSet outputs;
        outputs.stage((dir / "a.txt").string(), std::string_view("new a"));
        const std::vector<std::uint8_t> big(100000, 7);
        error = error_of([&] { outputs.stage((dir / "b.bin").string(), big); });
    }
    REQUIRE(::setrlimit(RLIMIT_FSIZE, &old_limit) == 0);
    REQUIRE(::sigaction(SIGXFSZ, &old_action, nullptr) == 0);
    REQUIRE(error);
    CHECK(error->exit_code() == 1);
    CHECK(std::string(error->what()) == (dir / "b.bin").string() + ": cannot write: File too large");
    CHECK(entries(dir) == std::vector<std::string>{"a.txt", "b.bin"});
    CHECK(file_bytes(dir / "a.txt") == "old a");
    CHECK(file_bytes(dir / "b.bin") == "old b");
}

TEST_CASE("a planted symlink is never written through", "[output]") {
    const fs::path dir = scratch_dir("output_safety_symlink");
    const fs::path victim = dir / "victim.txt";
    write_file(victim, "precious");
    fs::create_symlink(victim, dir / "link.txt");
    // At the destination: refused up front (exit 2) and at write time (exit 1).
    const auto checked = error_of([&] { rt::check_destination((dir / "link.txt").string()); });
    REQUIRE(checked);
    CHECK(checked->exit_code() == 2);
    CHECK_THAT(checked->what(), Catch::Contains("symbolic link"));
    const auto staged = error_of([&] { rt::write_file_atomically((dir / "link.txt").string(), std::vector<std::uint8_t>{1}); });
    REQUIRE(staged);
    CHECK(staged->exit_code() == 1);
    CHECK(file_bytes(victim) == "precious");
    CHECK(fs::is_symlink(dir / "link.txt"));
    CHECK(entries(dir) == std::vector<std::string>{"link.txt", "victim.txt"});
}

TEST_CASE("destinations that are not regular files are refused", "[output]") {
    const fs::path dir = scratch_dir("output_safety_special");
    fs::create_directory(dir / "folder.json");
    REQUIRE(::mkfifo((dir / "fifo.json").c_str(), 0600) == 0);
    for (const fs::path& p : {dir / "folder.json", dir / "fifo.json", fs::path("/dev/null")}) {
        INFO(p);
        const auto error = error_of([&] { rt::check_destination(p.string()); });
        REQUIRE(error);
        CHECK(error->exit_code() == 2);
        CHECK_THAT(error->what(), Catch::StartsWith(p.string() + ": cannot write: "));
    }
    CHECK(S_ISFIFO(mode_of(dir / "fifo.json")));
    CHECK(S_ISCHR(mode_of("/dev/null")));
    const auto empty = error_of([] { rt::check_destination(""); });
    REQUIRE(empty);
    CHECK(empty->exit_code() == 2);
    // A missing folder is a write failure (exit 1), as check_output_path has always said.
    const auto missing = error_of([&] { rt::check_destination((dir / "nowhere" / "x.json").string()); });
    REQUIRE(missing);
    CHECK(missing->exit_code() == 1);
    REQUIRE_NOTHROW(rt::check_destination((dir / "new.json").string()));
}

TEST_CASE("written files get 0666 minus the umask, or keep the replaced file's mode", "[output]") {
    const fs::path dir = scratch_dir("output_safety_mode");
    const mode_t old_mask = ::umask(027);
    rt::write_file_atomically((dir / "new.txt").string(), std::vector<std::uint8_t>{'n'});
    write_file(dir / "private.txt", "p");
    fs::permissions(dir / "private.txt", fs::perms(0600));
    rt::write_file_atomically((dir / "private.txt").string(), std::vector<std::uint8_t>{'q'});
    write_file(dir / "script.sh", "s");
    fs::permissions(dir / "script.sh", fs::perms(0755));
    rt::write_file_atomically((dir / "script.sh").string(), std::vector<std::uint8_t>{'t'});
    ::umask(old_mask);
    CHECK((mode_of(dir / "new.txt") & 07777) == 0640);
    CHECK((mode_of(dir / "private.txt") & 07777) == 0600);
    CHECK((mode_of(dir / "script.sh") & 07777) == 0755);
    CHECK(file_bytes(dir / "private.txt") == "q");
}

// ---- The CLI.

TEST_CASE("the --stats file does not follow a symlink planted at its old temp name", "[output][cli]") {
    const fs::path dir = scene_folder("cli_planted");
    write_file(dir / "victim.txt", "precious");
    fs::create_symlink("victim.txt", dir / ".stats.json.tmp");  // the fixed name raylanes once used
    fs::create_symlink("victim.txt", dir / ".out.ppm.tmp");
    const CliRun r = run_raylanes("render s.json -o out.ppm --quiet --stats stats.json", dir);
    INFO(r.err);
    CHECK(r.exit_code == 0);
    CHECK(file_bytes(dir / "victim.txt") == "precious");
    CHECK(fs::is_symlink(dir / ".stats.json.tmp"));
    CHECK(nlohmann::json::parse(file_bytes(dir / "stats.json"))["width"] == 8);
    CHECK(file_bytes(dir / "out.ppm").rfind("P6\n8 8\n255\n", 0) == 0);
}

TEST_CASE("a destination that is not a regular file is exit 2 before rendering", "[output][cli]") {
    const fs::path dir = scene_folder("cli_special");
    fs::create_directory(dir / "folder");
    REQUIRE(::mkfifo((dir / "fifo.json").c_str(), 0600) == 0);
    fs::create_symlink("keep.ppm", dir / "link.ppm");
    fs::create_directory(dir / "sub");
    std::vector<std::string> cases = {"-o out.ppm --stats folder", "-o out.ppm --stats fifo.json", "-o link.ppm",
                                      "-o folder/", "-o out.ppm --stats out.ppm",
                                      "-o out.ppm --stats ./sub/../out.ppm"};
    // A device node of our own, never /dev/null: a raylanes with the bug would replace it.
    const bool have_device = ::mknod((dir / "null").c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0;
    if (have_device) cases.push_back("-o out.ppm --stats null");
    else WARN("not root: no device node to test with (check_destination's test covers /dev/null)");
    const std::vector<std::string> before = entries(dir);
    for (const std::string& args : cases) {
        const CliRun r = run_raylanes("render s.json --quiet " + args, dir);
        INFO(args << ": " << r.err);
        CHECK(r.exit_code == 2);
        CHECK(r.err.rfind("raylanes: error: ", 0) == 0);
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
        CHECK(r.err.find("Success") == std::string::npos);
        CHECK(entries(dir) == before);  // no image rendered and written
    }
    CHECK(file_bytes(dir / "keep.ppm") == "old bytes");
    CHECK(S_ISFIFO(mode_of(dir / "fifo.json")));
    if (have_device) CHECK(S_ISCHR(mode_of(dir / "null")));
}

TEST_CASE("an empty -o or --stats is bad usage", "[output][cli]") {
    const fs::path dir = scene_folder("cli_empty");
    for (const std::string args : {"-o ''", "--output=", "-o out.ppm --stats ''", "-o out.ppm --stats="}) {
        const CliRun r = run_raylanes("render s.json --quiet " + args, dir);
        INFO(args << ": " << r.err);
        CHECK(r.exit_code == 2);
        CHECK(r.err.rfind("raylanes: error: ", 0) == 0);
        CHECK(entries(dir) == untouched);  // in particular no s.png
    }
}

TEST_CASE("when one output fails, no output of the run is committed", "[output][cli]") {
    const fs::path dir = scene_folder("cli_all_or_nothing");
    SECTION("the stats file hits the file-size limit after the image was staged") {
        // ulimit -f 1: files up to 1 KiB. The 203-byte image stages; the stats file, which
        // names the scene by a 406-character path, does not.
        std::string scene;
        for (int i = 0; i < 200; ++i) scene += "./";
        const CliRun r = run_raylanes("render " + scene + "s.json -o keep.ppm --quiet --stats stats.json", dir, "trap '' XFSZ; ulimit -f 1;");
        INFO(r.err);
        CHECK(r.exit_code == 1);
        CHECK(r.err == "raylanes: error: stats.json: cannot write: File too large\n");
        CHECK(entries(dir) == untouched);
        CHECK(file_bytes(dir / "keep.ppm") == "old bytes");
    }
    SECTION("--stats - into a full standard output") {
        const CliRun r = run_raylanes("render s.json -o keep.ppm --quiet --stats -", dir, "", ">/dev/full");
        INFO(r.err);
        CHECK(r.exit_code == 1);
        CHECK(r.err == "raylanes: error: standard output: cannot write: No space left on device\n");
        CHECK(entries(dir) == untouched);
        CHECK(file_bytes(dir / "keep.ppm") == "old bytes");
    }
    SECTION("the image hits the file-size limit") {
        const CliRun r = run_raylanes("render s.json -o keep.ppm --width 64 --quiet --stats stats.json", dir, "trap '' XFSZ; ulimit -f 1;");
        INFO(r.err);
        CHECK(r.exit_code == 1);
        CHECK(r.err == "raylanes: error: keep.ppm: cannot write: File too large\n");
        CHECK(entries(dir) == untouched);
    }
}

TEST_CASE("a write error on standard output is exit 1 with a message", "[output][cli]") {
    const fs::path dir = scene_folder("cli_full_stdout");
    REQUIRE(run_raylanes("render s.json -o a.ppm --quiet", dir).exit_code == 0);
    for (const std::string args : {"info s.json", "diff a.ppm a.ppm", "--help", "--version"}) {
        const CliRun r = run_raylanes(args, dir, "", ">/dev/full");
        INFO(args << ": " << r.err);
        CHECK(r.exit_code == 1);
        CHECK(r.err == "raylanes: error: standard output: cannot write: No space left on device\n");
        CHECK(run_raylanes(args, dir).exit_code == 0);  // the same to a file is fine
    }
}

TEST_CASE("50 concurrent runs sharing one stats path and one image all succeed", "[output][cli]") {
    const fs::path dir = scene_folder("cli_concurrent");
    std::string cmd = "cd '" + dir.string() + "' || exit 1; ";
    // Each run's exit code lands in rc.<i>; `wait` for all of them.
    for (int i = 0; i < 50; ++i)
        cmd += "( '" + raylanes_exe() + "' render s.json -o same.ppm --quiet --threads 1 --stats same.json 2>err." +
               std::to_string(i) + "; echo $? > rc." + std::to_string(i) + " ) & ";
    cmd += "wait";
    REQUIRE(std::system(cmd.c_str()) == 0);
    int failures = 0;
    for (int i = 0; i < 50; ++i) {
        const std::string rc = file_bytes(dir / ("rc." + std::to_string(i)));
        if (rc != "0\n") {
            ++failures;
            UNSCOPED_INFO("run " << i << ": exit " << rc << file_bytes(dir / ("err." + std::to_string(i))));
        }
        fs::remove(dir / ("rc." + std::to_string(i)));
        fs::remove(dir / ("err." + std::to_string(i)));
    }
    CHECK(failures == 0);
    const nlohmann::json stats = nlohmann::json::parse(file_bytes(dir / "same.json"));
    CHECK(stats["rays"]["primary"] == 64);
    CHECK(file_bytes(dir / "same.ppm").size() == std::string("P6\n8 8\n255\n").size() + 8 * 8 * 3);
    CHECK(entries(dir) == std::vector<std::string>{"keep.ppm", "s.json", "same.json", "same.ppm"});
}

TEST_CASE("a SIGTERM or SIGINT while writing removes the temp files and still kills", "[output][cli]") {
    for (const int sig : {SIGTERM, SIGINT}) {
        const fs::path dir = scene_folder(std::string("cli_signal_") + (sig == SIGTERM ? "term" : "int"));
        // Watch the folder: the moment the image's temp file appears, raylanes is writing it.
        const int watch = ::inotify_init1(IN_CLOEXEC);
        REQUIRE(watch >= 0);
        REQUIRE(::inotify_add_watch(watch, dir.c_str(), IN_CREATE) >= 0);

        // 2048x2048 PPM: 12 MiB to write and fsync after a fraction of a second of rendering.
        const std::string e = raylanes_exe();
        std::vector<std::string> args = {e, "render", "s.json", "-o", "big.ppm", "--width", "2048", "--height",
                                         "2048", "--quiet", "--stats", "big.json"};
        std::vector<char*> argv;
        for (std::string& a : args) argv.push_back(a.data());
        argv.push_back(nullptr);
        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
        posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
        const std::string cwd = fs::current_path().string();
        fs::current_path(dir);
        pid_t pid = -1;
        const int spawned = posix_spawn(&pid, e.c_str(), &actions, nullptr, argv.data(), environ);
        fs::current_path(cwd);
        posix_spawn_file_actions_destroy(&actions);
        REQUIRE(spawned == 0);

        bool seen = false;
        alignas(struct inotify_event) char buffer[4096];
        while (!seen) {
            struct pollfd p {watch, POLLIN, 0};
            if (::poll(&p, 1, 60000) <= 0) break;
            const ssize_t n = ::read(watch, buffer, sizeof buffer);
            for (ssize_t at = 0; at < n;) {
                const auto* event = reinterpret_cast<const struct inotify_event*>(buffer + at);
                if (event->len > 0 && std::string(event->name).rfind(".big.ppm.", 0) == 0) seen = true;
                at += ssize_t(sizeof(struct inotify_event) + event->len);
            }
        }
        if (seen) ::kill(pid, sig);
        int status = 0;
        REQUIRE(::waitpid(pid, &status, 0) == pid);
        ::close(watch);
        INFO("signal " << sig);
        REQUIRE(seen);
        CHECK(WIFSIGNALED(status));
        CHECK((WIFSIGNALED(status) ? WTERMSIG(status) : 0) == sig);
        CHECK(entries(dir) == untouched);
    }
}

TEST_CASE("a file-size limit hit while writing (SIGXFSZ) removes the temp files and still kills", "[output][cli]") {
    const fs::path dir = scene_folder("cli_signal_xfsz");
    // ulimit -f 1: the 64x64 PPM (12 KiB) crosses 1 KiB midway; SIGXFSZ is not ignored here.
    const std::string cmd = "cd '" + dir.string() + "' || exit 1; { (ulimit -f 1; exec '" + raylanes_exe() +
                            "' render s.json -o big.ppm --width 64 --height 64 --quiet --stats big.json);"
                            " echo $? > '" + dir.string() + ".rc'; } 2>/dev/null";
    REQUIRE(std::system(cmd.c_str()) == 0);
    CHECK(file_bytes(dir.string() + ".rc") == std::to_string(128 + SIGXFSZ) + "\n");
    CHECK(entries(dir) == untouched);
}
