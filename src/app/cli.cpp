// The raylanes command line: argument parsing, the three commands, progress and stats output.
#include "app/cli.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <thread>

#include "app/stats_json.h"
#include "bvh/bvh.h"
#include "core/error.h"
#include "image/image.h"
#include "render/renderer.h"
#include "render/scene_data.h"
#include "scene/default_scene.h"
#include "scene/describe.h"
#include "scene/load.h"

namespace rt::app {
namespace {

constexpr const char* usage_text =
    "usage:\n"
    "  raylanes render SCENE.json [-o OUT.png|.ppm|.hdr] [--width W] [--height H] [--samples N]\n"
    "                  [--max-depth D] [--mode scalar|packet|wavefront] [--isa auto|scalar|sse4.2|avx2|avx512]\n"
    "                  [--threads T] [--seed S] [--stats FILE.json|-] [--progress auto|always|never] [--quiet]\n"
    "                  [--max-rays-per-sample N]\n"
    "  raylanes info SCENE.json        counts, bounds, materials, ISAs\n"
    "  raylanes diff A B [--max-diff K] pixels that differ, max channel difference, PSNR; exit 1 over K\n"
    "  raylanes                        renders the built-in default scene to raylanes.png\n"
    "  raylanes --help | --version\n";

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// Splits "--flag=value" and "--flag value" forms; `i` advances past what was consumed.
class Args {
public:
    explicit Args(const std::vector<std::string>& a) : a_(a) {}
    [[nodiscard]] bool done() const { return i_ >= a_.size(); }
    [[nodiscard]] std::string next() { return a_[i_++]; }
    [[nodiscard]] std::string value(const std::string& flag, std::optional<std::string>& inline_value) {
        if (inline_value) return *std::exchange(inline_value, std::nullopt);
        if (done()) throw Error(flag + ": missing value");
        return next();
    }

private:
    const std::vector<std::string>& a_;
    std::size_t i_ = 0;
};

long long parse_integer(const std::string& flag, const std::string& text, long long lo, long long hi) {
    std::size_t used = 0;
    long long v = 0;
    try {
        v = std::stoll(text, &used, 10);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used != text.size() || text.empty() || v < lo || v > hi)
        throw Error(flag + ": expected an integer in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got '" +
                    text + "'");
    return v;
}

struct RenderArgs {
    std::string scene_path;
    bool use_default_scene = false;
    std::string output;
    std::optional<int> width, height, samples, max_depth;
    std::optional<std::uint32_t> seed;
    std::optional<std::uint64_t> max_rays_per_sample;
    Mode mode = Mode::wavefront;
    std::string isa = "auto";
    int threads = 0;
    std::string stats;
    std::string progress = "auto";
    bool quiet = false;
};

RenderArgs parse_render(Args& args) {
    RenderArgs r;
    while (!args.done()) {
        std::string a = args.next();
        std::optional<std::string> inline_value;
        if (a.rfind("--", 0) == 0 && a.find('=') != std::string::npos) {
            inline_value = a.substr(a.find('=') + 1);
            a = a.substr(0, a.find('='));
        }
        if (a == "-o" || a == "--output") {
            r.output = args.value(a, inline_value);
        } else if (a == "--width") {
            r.width = int(parse_integer(a, args.value(a, inline_value), 1, 65536));
        } else if (a == "--height") {
            r.height = int(parse_integer(a, args.value(a, inline_value), 1, 65536));
        } else if (a == "--samples") {
            r.samples = int(parse_integer(a, args.value(a, inline_value), 1, 1 << 20));
        } else if (a == "--max-depth") {
            r.max_depth = int(parse_integer(a, args.value(a, inline_value), 0, 1000));
        } else if (a == "--seed") {
            r.seed = std::uint32_t(parse_integer(a, args.value(a, inline_value), 0, 4294967295LL));
        } else if (a == "--max-rays-per-sample") {
            r.max_rays_per_sample = std::uint64_t(parse_integer(a, args.value(a, inline_value), 1, 1LL << 53));
        } else if (a == "--threads") {
            r.threads = int(parse_integer(a, args.value(a, inline_value), 1, 1024));
        } else if (a == "--mode") {
            const std::string m = args.value(a, inline_value);
            if (m == "scalar") r.mode = Mode::scalar;
            else if (m == "packet") r.mode = Mode::packet;
            else if (m == "wavefront") r.mode = Mode::wavefront;
            else throw Error("--mode: expected scalar, packet or wavefront, got '" + m + "'");
        } else if (a == "--isa") {
            r.isa = args.value(a, inline_value);
        } else if (a == "--stats") {
            r.stats = args.value(a, inline_value);
        } else if (a == "--progress") {
            r.progress = args.value(a, inline_value);
            if (r.progress != "auto" && r.progress != "always" && r.progress != "never")
                throw Error("--progress: expected auto, always or never, got '" + r.progress + "'");
        } else if (a == "--quiet" || a == "-q") {
            r.quiet = true;
        } else if (!a.empty() && a[0] == '-') {
            throw Error("render: unknown option '" + a + "' (see raylanes --help)");
        } else if (r.scene_path.empty()) {
            r.scene_path = a;
        } else {
            throw Error("render: more than one scene file given ('" + r.scene_path + "', '" + a + "')");
        }
    }
    if (r.scene_path.empty() && !r.use_default_scene) throw Error("render: missing SCENE.json (see raylanes --help)");
    return r;
}

simd::Isa resolve_isa(const std::string& name) {
    if (name == "auto") return simd::best_isa();
    const std::optional<simd::Isa> isa = simd::parse_isa(name);
    if (!isa) throw Error("--isa: expected auto, scalar, sse4.2, avx2 or avx512, got '" + name + "'");
    if (!simd::cpu_supports(*isa)) {
        std::string have;
        for (simd::Isa i : simd::built_isas())
            if (simd::cpu_supports(i)) have += std::string(have.empty() ? "" : " ") + simd::isa_name(i);
        throw Error(std::string("--isa ") + simd::isa_name(*isa) + ": this CPU does not support it (it supports: " +
                    have + ")");
    }
    return *isa;
}

/// Applies command-line overrides and checks them as the scene loader would.
void apply_overrides(const RenderArgs& r, Scene& scene) {
    if (r.width) scene.camera.width = *r.width;
    if (r.height) scene.camera.height = *r.height;
    if (r.samples) scene.render.samples = *r.samples;
    if (r.max_depth) scene.render.max_depth = *r.max_depth;
    if (r.seed) scene.render.seed = *r.seed;
    if (r.max_rays_per_sample) scene.render.max_rays_per_sample = *r.max_rays_per_sample;
    if (std::uint64_t(scene.camera.width) * std::uint64_t(scene.camera.height) > (std::uint64_t(1) << 28))
        throw Error("--width/--height: " + std::to_string(scene.camera.width) + "x" +
                    std::to_string(scene.camera.height) + " is more than 2^28 pixels");
    if (scene.render.sampler == Sampler::jittered) {
        const int n = int(std::lround(std::sqrt(double(scene.render.samples))));
        if (n * n != scene.render.samples)
            throw Error("--samples: the jittered sampler needs a perfect square (n x n strata), got " +
                        std::to_string(scene.render.samples));
    }
}

/// Writes `text` to `path` atomically (temporary file in the same folder, then rename).
void write_text_atomic(const std::string& path, const std::string& text) {
    namespace fs = std::filesystem;
    const fs::path target(path);
    const fs::path tmp = target.parent_path() / ("." + target.filename().string() + ".tmp");
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        out << text;
        out.flush();
        if (!out) {
            std::error_code ec;
            fs::remove(tmp, ec);
            throw Error(path + ": cannot write stats", 1);
        }
    }
    std::error_code ec;
    fs::rename(tmp, target, ec);
    if (ec) {
        fs::remove(tmp, ec);
        throw Error(path + ": cannot write stats: " + ec.message(), 1);
    }
}

void check_stats_path(const std::string& path) {
    if (path.empty() || path == "-") return;
    namespace fs = std::filesystem;
    const fs::path dir = fs::path(path).parent_path().empty() ? fs::path(".") : fs::path(path).parent_path();
    std::error_code ec;
    if (!fs::is_directory(dir, ec) || access(dir.c_str(), W_OK) != 0)
        throw Error(path + ": cannot write stats: folder '" + dir.string() + "' does not exist or is not writable");
}

/// A one-line progress bar on stderr, with the elapsed time; the renderer calls update() at
/// least four times a second, and the bar is redrawn whenever its text changes.
class ProgressBar {
public:
    explicit ProgressBar(bool enabled) : enabled_(enabled) {}
    void update(double fraction) {
        if (!enabled_) return;
        const int permille = int(std::min(fraction, 1.0) * 1000.0);
        const int seconds = int(seconds_since(start_));
        if (permille == last_ && seconds == last_seconds_) return;
        last_ = permille;
        last_seconds_ = seconds;
        const int filled = permille * 40 / 1000;
        std::fprintf(stderr, "\r[%.*s%*s] %5.1f%% %4d s", filled, "########################################",
                     40 - filled, "", permille / 10.0, seconds);
        std::fflush(stderr);
    }
    void finish() {
        if (enabled_ && last_ >= 0) std::fprintf(stderr, "\r%*s\r", 56, "");
    }

private:
    bool enabled_;
    int last_ = -1, last_seconds_ = -1;
    Clock::time_point start_ = Clock::now();
};

int cmd_render(RenderArgs r) {
    const auto t_load = Clock::now();
    Scene scene;
    try {
        scene = r.use_default_scene ? parse_scene(default_scene_json(), "<default scene>") : load_scene_file(r.scene_path);
    } catch (const std::bad_alloc&) {
        throw Error((r.use_default_scene ? "<default scene>" : r.scene_path) + ": out of memory while loading the scene");
    }
    const double load_s = seconds_since(t_load);
    apply_overrides(r, scene);

    if (r.output.empty()) {
        r.output = r.use_default_scene ? "raylanes.png"
                                       : std::filesystem::path(r.scene_path).stem().string() + ".png";
    }
    check_output_path(r.output);
    check_stats_path(r.stats);

    RenderOptions options;
    options.mode = r.mode;
    options.isa = r.mode == Mode::scalar ? simd::Isa::scalar : resolve_isa(r.isa);
    if (r.mode == Mode::scalar && r.isa != "auto" && r.isa != "scalar") (void)resolve_isa(r.isa);
    options.threads = r.threads > 0 ? r.threads : int(std::max(1u, std::thread::hardware_concurrency()));
    const bool show = r.progress == "always" || (r.progress == "auto" && !r.quiet && isatty(STDERR_FILENO));
    ProgressBar bar(show);
    options.progress = [&](double f) { bar.update(f); };

    RenderResult result = render(scene, options);
    bar.finish();

    const auto t_write = Clock::now();
    write_image(r.output, result.image, scene.render.tonemap);
    const double write_s = seconds_since(t_write);

    if (!r.stats.empty()) {
        const StatsInput in{r.use_default_scene ? "<default>" : r.scene_path,
                            r.mode,
                            options.threads,
                            scene.camera.width,
                            scene.camera.height,
                            scene.render.samples,
                            load_s,
                            result.build_seconds,
                            result.seconds,
                            write_s};
        const std::string text = stats_json(in, result);
        if (r.stats == "-") {
            std::fwrite(text.data(), 1, text.size(), stdout);
        } else {
            write_text_atomic(r.stats, text);
        }
    }
    if (!r.quiet) {
        std::uint64_t rays = 0;
        for (const BounceStats& b : result.counters.bounces) rays += b.rays + b.shadow_rays;
        std::fprintf(stderr, "raylanes: wrote %s (%dx%d, %d spp, %s/%s, %d threads) in %.3f s, %.1f Mrays/s\n",
                     r.output.c_str(), scene.camera.width, scene.camera.height, scene.render.samples,
                     mode_name(r.mode), simd::isa_name(result.isa), options.threads, result.seconds,
                     result.seconds > 0 ? double(rays) / result.seconds / 1e6 : 0.0);
    }
    return 0;
}

int cmd_info(Args& args) {
    if (args.done()) throw Error("info: missing SCENE.json");
    const std::string path = args.next();
    if (!args.done()) throw Error("info: unexpected argument '" + args.next() + "'");
    const Scene scene = load_scene_file(path);
    describe_scene(scene, std::cout);
    const SceneData data = make_scene_data(scene, int(std::max(1u, std::thread::hardware_concurrency())));
    std::cout << describe_bvh(data.bvh.stats) << describe_wide(data.wide.stats);
    std::cout << "isa: " << simd::isa_report() << "\n";
    return 0;
}

int cmd_diff(Args& args) {
    std::vector<std::string> files;
    double max_diff = 0;
    while (!args.done()) {
        std::string a = args.next();
        std::optional<std::string> inline_value;
        if (a.rfind("--max-diff=", 0) == 0) {
            inline_value = a.substr(11);
            a = "--max-diff";
        }
        if (a == "--max-diff") {
            const std::string v = args.value(a, inline_value);
            char* end = nullptr;
            max_diff = std::strtod(v.c_str(), &end);
            if (v.empty() || *end != '\0' || !(max_diff >= 0))
                throw Error("--max-diff: expected a number >= 0, got '" + v + "'");
        } else if (!a.empty() && a[0] == '-') {
            throw Error("diff: unknown option '" + a + "'");
        } else {
            files.push_back(a);
        }
    }
    if (files.size() != 2) throw Error("diff: expected two images, got " + std::to_string(files.size()));
    bool hdr_a = false, hdr_b = false;
    const Image a = read_image(files[0], &hdr_a);
    const Image b = read_image(files[1], &hdr_b);
    const ImageDiff d = diff_images(a, b, hdr_a || hdr_b);
    std::printf("differing pixels: %lld of %lld\nmax channel difference: %g\nPSNR: %s dB\n", d.differing_pixels,
                (long long)a.width * a.height, d.max_diff,
                std::isinf(d.psnr_db) ? "inf" : std::to_string(d.psnr_db).c_str());
    return d.max_diff > max_diff ? 1 : 0;
}

}  // namespace

int run(const std::vector<std::string>& argv) {
    try {
        Args args(argv);
        if (args.done()) {
            RenderArgs r;
            r.use_default_scene = true;
            return cmd_render(r);
        }
        const std::string command = args.next();
        if (command == "render") return cmd_render(parse_render(args));
        if (command == "info") return cmd_info(args);
        if (command == "diff") return cmd_diff(args);
        if (command == "--help" || command == "-h" || command == "help") {
            std::fputs(usage_text, stdout);
            return 0;
        }
        if (command == "--version") {
            std::printf("raylanes 0.1.0\nisa: %s\n", simd::isa_report().c_str());
            return 0;
        }
        throw Error("unknown command '" + command + "'\n" + usage_text);
    } catch (const Error& e) {
        std::fprintf(stderr, "raylanes: error: %s\n", e.what());
        return e.exit_code();
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "raylanes: error: out of memory\n");
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "raylanes: error: %s\n", e.what());
        return 1;
    }
}

}  // namespace rt::app
