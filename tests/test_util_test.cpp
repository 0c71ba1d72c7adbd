// The tests' shared CLI runner (tests/test_util.h): what it captures, and that it leaves the folder as the command did.
#include <catch2/catch.hpp>

#include <filesystem>
#include <set>
#include <string>

#include "test_util.h"

namespace fs = std::filesystem;

TEST_CASE("run_in captures standard output, standard error and the exit code, and leaves the folder clean", "[test_util]") {
    const fs::path dir = rt::test::scratch_dir("test_util_run_in");
    const rt::test::CliRun r = rt::test::run_in(dir, "{ printf 'out\\n'; printf 'err\\n' >&2; touch made; exit 3; }");
    CHECK(r.exit_code == 3);
    CHECK(r.out == "out\n");
    CHECK(r.err == "err\n");
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
    CHECK(names == std::set<std::string>{"made"});
    // The prefix runs first in the same shell; stdout_to replaces the capture of standard output.
    const rt::test::CliRun prefixed = rt::test::run_in(dir, "echo \"$X\"", "X=seen;");
    CHECK(prefixed.out == "seen\n");
    const rt::test::CliRun redirected = rt::test::run_in(dir, "echo gone", "", ">/dev/null");
    CHECK(redirected.exit_code == 0);
    CHECK(redirected.out.empty());
}

TEST_CASE("run_raylanes runs the built binary in the folder, with standard input from /dev/null", "[test_util][cli]") {
    const fs::path dir = rt::test::scratch_dir("test_util_raylanes");
    const rt::test::CliRun help = rt::test::run_raylanes("--help", dir);
    CHECK(help.exit_code == 0);
    CHECK(help.out.find("raylanes COMMAND --help") != std::string::npos);
    const rt::test::CliRun missing = rt::test::run_raylanes("render nothere.json", dir);
    CHECK(missing.exit_code == 2);
    CHECK(missing.err == "raylanes: error: nothere.json: cannot read scene file: No such file or directory\n");
    CHECK(fs::is_empty(dir));
}

TEST_CASE("unique_tmp_path never returns a path twice and names the process", "[test_util]") {
    std::set<std::string> seen;
    for (int i = 0; i < 100; ++i) seen.insert(rt::test::unique_tmp_path("x").string());
    CHECK(seen.size() == 100);
    std::string pid = ".";  // appended piecewise: GCC 12's -Wrestrict misfires on "." + std::string
    pid += std::to_string(long(getpid()));
    pid += ".";
    CHECK(seen.begin()->find(pid) != std::string::npos);
}
