// --stats' machine block, --summary's table, and the --report page, loaded in headless Chromium.
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include "test_util.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using rt::test::CliRun;
using rt::test::file_bytes;
using rt::test::run_raylanes;
using rt::test::scratch_dir;

void copy_scene(const fs::path& dir) {
    fs::copy_file(std::string(RT_SOURCE_DIR) + "/tests/data/aov/divergent.json", dir / "scene.json");
}

/// The value at a dotted path ("bounces.1.rays", "machine.cpu") of the stats document.
const json& at_path(const json& doc, const std::string& path) {
    const json* j = &doc;
    std::stringstream parts(path);
    std::string part;
    while (std::getline(parts, part, '.')) {
        if (j->is_array()) j = &j->at(std::size_t(std::stoul(part)));
        else j = &j->at(part);
    }
    return *j;
}

std::string unescape_html(std::string s) {
    const std::pair<const char*, const char*> entities[] = {{"&quot;", "\""}, {"&lt;", "<"}, {"&gt;", ">"}, {"&amp;", "&"}};
    for (const auto& [from, to] : entities)
        for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + 1))
            s.replace(at, std::strlen(from), to);
    return s;
}

}  // namespace

TEST_CASE("render --stats has the machine block and keeps every field", "[report][cli]") {
    const fs::path dir = scratch_dir("report_stats");
    copy_scene(dir);
    REQUIRE(run_raylanes("render scene.json -o out.png --stats s.json --quiet --threads 1", dir).exit_code == 0);
    const json s = json::parse(file_bytes(dir / "s.json"));
    for (const char* key : {"scene", "mode", "isa", "lanes", "threads", "width", "height", "samples", "rays", "time_s",
                            "mrays_per_s", "bounces", "machine"})
        CHECK(s.contains(key));
    const json& m = s["machine"];
    CHECK(m["cpu"].is_string());
    CHECK(!m["cpu"].get<std::string>().empty());
    REQUIRE(m["isas"].is_array());
    CHECK(m["isas"][0] == "scalar");
    CHECK(std::find(m["isas"].begin(), m["isas"].end(), s["isa"]) != m["isas"].end());
    CHECK(m["compiler"].get<std::string>().rfind("g++ ", 0) == 0);
    CHECK(m["build_type"] == RT_BUILD_TYPE);  // this build's CMAKE_BUILD_TYPE (Release, RelWithDebInfo for asan)
    CHECK(m["version"] == "0.1.0");
    // A short hash, or "unknown" when built outside git.
    CHECK(std::regex_match(m["commit"].get<std::string>(), std::regex("[0-9a-f]{4,40}|unknown")));
}

TEST_CASE("render --summary prints rays, lane use, stage times and Mrays/s on stderr", "[report][cli]") {
    const fs::path dir = scratch_dir("report_summary");
    copy_scene(dir);
    const CliRun summary = run_raylanes("render scene.json -o out.png --summary --stats s.json --quiet --threads 1", dir);
    REQUIRE(summary.exit_code == 0);
    const std::string err = summary.err;
    const json s = json::parse(file_bytes(dir / "s.json"));
    INFO(err);
    CHECK(err.find("depth") != std::string::npos);
    CHECK(err.find("intersect") != std::string::npos);
    CHECK(err.find("Mrays/s") != std::string::npos);
    // One row per bounce, with the stats' ray counts.
    for (const json& b : s["bounces"]) {
        const std::regex row("\n" + std::to_string(b["depth"].get<int>()) + " +" + std::to_string(b["rays"].get<long>()) +
                             " +" + std::to_string(b["shadow_rays"].get<long>()) + " ");
        CHECK(std::regex_search(err, row));
    }
    CHECK(err.find(std::to_string(s["rays"]["total"].get<long>())) != std::string::npos);
}

TEST_CASE("render --report writes one self-contained page", "[report][cli]") {
    const fs::path dir = scratch_dir("report_page");
    copy_scene(dir);
    REQUIRE(run_raylanes("render scene.json -o out.png --aov lanes,nodes --report r.html --quiet", dir).exit_code == 0);
    const std::string page = file_bytes(dir / "r.html");
    CHECK(page.rfind("<!DOCTYPE html>", 0) == 0);
    // The image and both AOVs, inline; nothing fetched from anywhere.
    std::size_t images = 0;
    for (std::size_t at = page.find("src=\"data:image/png;base64,"); at != std::string::npos;
         at = page.find("src=\"data:image/png;base64,", at + 1))
        ++images;
    CHECK(images == 3);
    CHECK(!std::regex_search(page, std::regex("(src|href)=\"(https?:)?//")));
    CHECK(page.find("<link") == std::string::npos);
    // Bad report paths are usage errors, found before rendering.
    CHECK(run_raylanes("render scene.json -o x.png --report r.txt --quiet", dir).exit_code == 2);
    CHECK(run_raylanes("render scene.json -o x.png --report no/such/r.html --quiet", dir).exit_code == 2);
    CHECK(!fs::exists(dir / "x.png"));
}

TEST_CASE("the --report page shows the stats file's numbers in a real browser, without console errors",
          "[report][browser]") {
    const char* ci = std::getenv("CI");
    const bool in_ci = ci != nullptr && std::string(ci) == "true";
    std::string browser;
    for (const char* candidate : {"/usr/bin/chromium", "/usr/bin/chromium-browser"})
        if (fs::exists(candidate)) browser = candidate;
    if (browser.empty()) {
        // In CI scripts/setup.sh installs chromium, so there a missing browser is a failure.
        if (in_ci) FAIL("chromium is not installed (scripts/setup.sh installs it)");
        WARN("skipping: chromium is not installed (scripts/setup.sh installs it)");
        return;
    }
    const fs::path dir = scratch_dir("report_browser");
    copy_scene(dir);
    REQUIRE(run_raylanes("render scene.json -o out.png --mode wavefront --aov lanes --stats s.json --report r.html --quiet",
                     dir).exit_code == 0);
    const json stats = json::parse(file_bytes(dir / "s.json"));
    const std::string chromium = "'" + browser + "' --headless --disable-gpu --no-sandbox --no-first-run "
                                 "--user-data-dir='" + (dir / "profile").string() + "' "
                                 "--enable-logging=stderr --v=0 --dump-dom 'file://" + (dir / "r.html").string() + "'";
    const CliRun browser_run = rt::test::run_in(dir, chromium + " </dev/null", "timeout 120");
    REQUIRE(browser_run.exit_code == 0);
    const std::string dom = browser_run.out;
    const std::string log = browser_run.err;
    INFO(log);
    // The script ran to its end and logged nothing to the console.
    CHECK(dom.find("data-ready=\"1\"") != std::string::npos);
    CHECK(log.find(":CONSOLE(") == std::string::npos);
    // Every figure the page shows equals the stats file's.
    const std::regex cell("data-key=\"([^\"]+)\" data-value=\"([^\"]*)\"");
    std::map<std::string, int> seen;
    for (auto it = std::sregex_iterator(dom.begin(), dom.end(), cell); it != std::sregex_iterator(); ++it) {
        const std::string key = (*it)[1], shown = unescape_html((*it)[2]);
        ++seen[key];
        INFO(key << " = " << shown);
        const json& expected = at_path(stats, key);
        if (expected.is_number()) CHECK(std::stod(shown) == expected.get<double>());
        else if (expected.is_array()) CHECK(shown == [&] {
            std::string joined;
            for (const json& e : expected) joined += (joined.empty() ? "" : " ") + e.get<std::string>();
            return joined;
        }());
        else CHECK(shown == expected.get<std::string>());
    }
    for (const char* key : {"rays.total", "mrays_per_s", "time_s.render", "bounces.0.lane_utilization",
                            "bounces.1.rays", "bounces.0.time_s.intersect", "machine.cpu", "machine.commit"})
        CHECK(seen.count(key) == 1);
    // Both charts are drawn, one bar per bounce.
    CHECK(dom.find("id=\"chart-rays\"") != std::string::npos);
    CHECK(dom.find("id=\"chart-lanes\"") != std::string::npos);
}
