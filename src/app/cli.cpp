// The raylanes command line: argument parsing, the three commands, progress and stats output.
#include "app/cli.h"

#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <optional>
#include <thread>

#include "app/distributed.h"
#include "app/explain.h"
#include "app/overrides.h"
#include "app/report.h"
#include "app/stats_json.h"
#include "app/usage.h"
#include "bvh/bvh.h"
#include "core/error.h"
#include "core/input_file.h"
#include "image/atomic_file.h"
#include "image/image.h"
#include "render/aov.h"
#include "render/renderer.h"
#include "render/scene_data.h"
#include "scene/default_scene.h"
#include "scene/describe.h"
#include "scene/load.h"

namespace rt::app {
namespace {

using Clock = std::chrono::steady_clock;

/// Flushes standard output; throws rt::Error(1) when anything written to it was lost
/// (a full disk, a closed descriptor), so `raylanes info > /dev/full` does not exit 0.
void check_stdout() {
    errno = 0;
    std::cout.flush();  // synced with stdio: a failing flush sets stdout's error flag and errno
    int err = errno;
    if (std::fflush(stdout) != 0) err = errno;
    if (std::ferror(stdout) || !std::cout)
        throw Error(std::string("standard output: cannot write") + (err != 0 ? std::string(": ") + std::strerror(err) : ""),
                    1);
}

/// When run() started: `--stats` time_s.elapsed counts from here.
Clock::time_point run_started = Clock::now();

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

/// "X0,Y0,X1,Y1": four integers, the window x0 <= x < x1, y0 <= y < y1 (checked against the
/// image size once the scene is loaded).
PixelWindow parse_window(const std::string& flag, const std::string& text) {
    std::vector<long long> v;
    std::size_t at = 0;
    while (v.size() < 5) {
        const std::size_t comma = text.find(',', at);
        v.push_back(parse_integer(flag + " (X0,Y0,X1,Y1)", text.substr(at, comma - at), 0, 65536));
        if (comma == std::string::npos) break;
        at = comma + 1;
    }
    if (v.size() != 4) throw Error(flag + ": expected X0,Y0,X1,Y1 (four integers), got '" + text + "'");
    return {int(v[0]), int(v[1]), int(v[2]), int(v[3])};
}

PixelVector& pixels(Image& i) { return i.rgb; }
const PixelVector& pixels(const Image& i) { return i.rgb; }
std::vector<float>& pixels(GreyImage& i) { return i.values; }
const std::vector<float>& pixels(const GreyImage& i) { return i.values; }

/// The pixels of `w` out of a row-major picture of `channels` floats per pixel.
template <class Picture>
[[nodiscard]] Picture cut_window(const Picture& full, const PixelWindow& w, int channels) {
    Picture out;
    out.width = w.x1 - w.x0;
    out.height = w.y1 - w.y0;
    const std::size_t row = std::size_t(out.width) * std::size_t(channels);
    pixels(out).resize(row * std::size_t(out.height));
    for (int y = 0; y < out.height; ++y) {
        const std::size_t first = (std::size_t(w.y0 + y) * std::size_t(full.width) + std::size_t(w.x0)) * std::size_t(channels);
        std::copy_n(pixels(full).begin() + std::ptrdiff_t(first), row, pixels(out).begin() + std::ptrdiff_t(row * std::size_t(y)));
    }
    return out;
}

struct RenderArgs {
    std::string scene_path;
    bool use_default_scene = false;
    std::string output;
    SceneOverrides overrides;
    std::optional<PixelWindow> crop;
    Mode mode = Mode::wavefront;
    std::string isa = "auto";
    int threads = 0;
    std::string stats;
    std::string progress = "auto";
    bool quiet = false;
    std::vector<AovKind> aovs;  ///< --aov: written beside the image (render/aov.h)
    bool summary = false;       ///< --summary: a table on stderr
    std::string report;         ///< --report: one HTML page (app/report.h)
    bool help = false;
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
            if (r.output.empty()) throw Error(a + ": expected an image file name, got ''");
        } else if (parse_override(a, [&] { return args.value(a, inline_value); }, r.overrides)) {
            // --width, --height, --samples, --max-depth, --seed, --sampler, --max-rays-per-sample
        } else if (a == "--threads") {
            r.threads = int(parse_integer(a, args.value(a, inline_value), 0, 1024));
        } else if (a == "--crop") {
            r.crop = parse_window(a, args.value(a, inline_value));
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
            if (r.stats.empty()) throw Error("--stats: expected a file name or '-', got ''");
        } else if (a == "--progress") {
            r.progress = args.value(a, inline_value);
            if (r.progress != "auto" && r.progress != "always" && r.progress != "never")
                throw Error("--progress: expected auto, always or never, got '" + r.progress + "'");
        } else if (a == "--aov") {
            r.aovs = parse_aov_list(args.value(a, inline_value));
        } else if (a == "--summary") {
            r.summary = true;
        } else if (a == "--report") {
            r.report = args.value(a, inline_value);
            check_report_path(r.report);
        } else if (a == "--quiet" || a == "-q") {
            r.quiet = true;
        } else if (a == "--help" || a == "-h") {
            r.help = true;
        } else if (!a.empty() && a[0] == '-') {
            throw unknown_option("render", a);
        } else if (r.scene_path.empty()) {
            r.scene_path = a;
        } else {
            throw Error("render: more than one scene file given ('" + r.scene_path + "', '" + a + "')");
        }
    }
    if (r.scene_path.empty() && !r.use_default_scene && !r.help)
        throw Error("render: missing SCENE.json (see raylanes render --help)");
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

/// Checks every output destination before any work is spent (image/atomic_file.h).
void check_outputs(const RenderArgs& r) {
    check_output_path(r.output);
    // Every other output of the run, named by the option that asked for it.
    std::vector<std::pair<std::string, std::string>> others;
    if (!r.stats.empty() && r.stats != "-") others.emplace_back("--stats", r.stats);
    if (!r.report.empty()) others.emplace_back("--report", r.report);
    for (const AovKind kind : r.aovs)
        for (const char* ext : {".png", ".pfm"}) others.emplace_back("--aov", aov_path(r.output, kind, ext));
    for (std::size_t i = 0; i < others.size(); ++i) {
        const auto& [option, path] = others[i];
        check_destination(path);
        if (same_destination(r.output, path)) throw Error(option + " " + path + ": is also the image (-o " + r.output + ")");
        for (std::size_t j = 0; j < i; ++j)
            if (same_destination(others[j].second, path))
                throw Error(option + " " + path + ": is also the output of " + others[j].first);
    }
}

/// Writes `text` to standard output and flushes it; throws rt::Error(1) when that fails.
void write_stdout(const std::string& text) {
    std::fwrite(text.data(), 1, text.size(), stdout);
    check_stdout();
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
    if (r.help) {
        std::fputs(command_usage("render").c_str(), stdout);
        return 0;
    }
    if (r.output.empty()) {
        r.output = r.use_default_scene ? "raylanes.png"
                                       : std::filesystem::path(r.scene_path).stem().string() + ".png";
    }
    if (is_root()) check_outputs(r);  // only rank 0 of an MPI job writes (docs/distributed.md)

    const auto t_load = Clock::now();
    Scene scene;
    try {
        scene = r.use_default_scene ? parse_scene(default_scene_json(), "<default scene>") : load_scene_file(r.scene_path);
    } catch (const std::bad_alloc&) {
        throw Error((r.use_default_scene ? "<default scene>" : r.scene_path) + ": out of memory while loading the scene");
    }
    const double load_s = seconds_since(t_load);
    apply_overrides(r.overrides, scene);
    if (r.crop) {
        const PixelWindow& w = *r.crop;
        if (!(w.x0 < w.x1 && w.y0 < w.y1 && w.x1 <= scene.camera.width && w.y1 <= scene.camera.height))
            throw Error("--crop: " + std::to_string(w.x0) + "," + std::to_string(w.y0) + "," + std::to_string(w.x1) + "," +
                        std::to_string(w.y1) + " is not a window of the " + std::to_string(scene.camera.width) + "x" +
                        std::to_string(scene.camera.height) + " image (0 <= X0 < X1 <= width, 0 <= Y0 < Y1 <= height)");
    }

    RenderOptions options;
    options.window = r.crop;
    options.mode = r.mode;
    options.isa = r.mode == Mode::scalar ? simd::Isa::scalar : resolve_isa(r.isa);
    if (r.mode == Mode::scalar && r.isa != "auto" && r.isa != "scalar") (void)resolve_isa(r.isa);
    options.threads = r.threads > 0 ? r.threads : int(std::max(1u, std::thread::hardware_concurrency()));
    const bool show = r.progress == "always" || (r.progress == "auto" && !r.quiet && isatty(STDERR_FILENO));
    ProgressBar bar(show);
    // No bar, no callback: the renderer then starts no thread to call it.
    if (show) options.progress = [&](double f) { bar.update(f); };
    // PNG and PPM are written from 8-bit pixels: the rendering threads tonemap each tile as it
    // finishes, so no single-threaded pass over the frame is left for after the render. Unless a
    // report needs the float image too, it is not made (RenderOptions::float_image).
    if (is_root() && !r.crop && is_8bit_format(r.output)) {
        options.rgb8 = scene.render.tonemap;
        options.float_image = !r.report.empty();
    }

    Frame frame = render_frame(scene, options);  // one process, or every rank of an MPI job
    bar.finish();
    if (!is_root()) return 0;
    RenderResult& result = frame.result;
    if (r.crop) result.image = cut_window(result.image, *r.crop, 3);

    // Every output is staged first and renamed only when all were written (docs/security.md).
    OutputSet outputs;
    const auto t_write = Clock::now();
    if (!result.rgb8.empty()) {
        // --threads bounds the PNG's compressing threads too: a 1-thread run uses one core.
        stage_image_rgb8(outputs, r.output, result.image.width, result.image.height, result.rgb8.data(),
                         options.threads);
    } else {
        outputs.stage(r.output, encode_image(r.output, result.image, scene.render.tonemap));
    }
    const double write_s = seconds_since(t_write);

    std::vector<AovImage> aovs;
    if (!r.aovs.empty()) {
        options.rgb8.reset();
        aovs = render_aovs(scene, options, r.aovs);
        if (r.crop)
            for (AovImage& aov : aovs) aov.values = cut_window(aov.values, *r.crop, 1);
        stage_aov_files(r.output, aovs, outputs);
    }

    if (!r.stats.empty() || r.summary || !r.report.empty()) {
        const StatsInput in{r.use_default_scene ? "<default>" : r.scene_path,
                            r.mode,
                            options.threads,
                            scene.camera.width,
                            scene.camera.height,
                            scene.render.samples,
                            load_s,
                            result.build_seconds,
                            result.seconds,
                            write_s,
                            r.crop,
                            seconds_since(run_started)};
        const std::string text = stats_json(in, result, frame.distributed);
        if (r.stats == "-") {
            write_stdout(text);
        } else if (!r.stats.empty()) {
            outputs.stage(r.stats, text);
        }
        if (r.summary) std::fputs(summary_text(in, result).c_str(), stderr);
        if (!r.report.empty()) stage_report(r.report, in.scene, text, result.image, scene.render.tonemap, aovs, outputs);
    }
    outputs.commit();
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
    std::string path;
    while (!args.done()) {
        const std::string a = args.next();
        if (a == "--help" || a == "-h") {
            std::fputs(command_usage("info").c_str(), stdout);
            return 0;
        }
        if (!a.empty() && a[0] == '-') throw unknown_option("info", a);
        if (!path.empty()) throw Error("info: unexpected argument '" + a + "'");
        path = a;
    }
    if (path.empty()) throw Error("info: missing SCENE.json (see raylanes info --help)");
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
        } else if (a == "--help" || a == "-h") {
            std::fputs(command_usage("diff").c_str(), stdout);
            return 0;
        } else if (!a.empty() && a[0] == '-') {
            throw unknown_option("diff", a);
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

/// True for a first argument that names a scene rather than a command: a .json name, or a file.
bool looks_like_scene(const std::string& arg) {
    if (arg.empty() || arg[0] == '-') return false;
    if (arg.size() > 5 && arg.compare(arg.size() - 5, 5, ".json") == 0) return true;
    std::error_code ec;
    return std::filesystem::is_regular_file(arg, ec);
}

/// Takes `--max-input-size N[K|M|G]` (a global option, valid with every command) out of `argv`
/// and applies it (core/input_file.h; docs/security.md).
std::vector<std::string> take_input_limit(std::vector<std::string> argv) {
    const std::string flag = "--max-input-size";
    for (std::size_t i = 0; i < argv.size();) {
        std::string text;
        if (argv[i] == flag) {
            if (i + 1 >= argv.size()) throw Error(flag + ": missing value");
            text = argv[i + 1];
            argv.erase(argv.begin() + std::ptrdiff_t(i), argv.begin() + std::ptrdiff_t(i) + 2);
        } else if (argv[i].rfind(flag + "=", 0) == 0) {
            text = argv[i].substr(flag.size() + 1);
            argv.erase(argv.begin() + std::ptrdiff_t(i));
        } else {
            ++i;
            continue;
        }
        int shift = 0;
        std::string digits = text;
        if (!digits.empty()) {
            const char unit = char(std::toupper(static_cast<unsigned char>(digits.back())));
            shift = unit == 'K' ? 10 : unit == 'M' ? 20 : unit == 'G' ? 30 : 0;
            if (shift != 0) digits.pop_back();
        }
        const long long limit = 1LL << 40;
        const long long v = parse_integer(flag, digits, 1, limit >> shift);
        set_max_input_bytes(std::uint64_t(v) << shift);
    }
    return argv;
}

/// Prints the one error line (in an MPI job: once, for the whole job) and returns the exit code.
int report_error(int code, std::string message) {
    bool print = true;
    code = on_error(code, message, print);
    if (print) std::fprintf(stderr, "raylanes: error: %s\n", message.c_str());
    return code;
}

}  // namespace

int run(const std::vector<std::string>& all_argv) {
    run_started = Clock::now();
    try {
        const std::vector<std::string> argv = take_input_limit(all_argv);
        Args args(argv);
        if (args.done()) {
            RenderArgs r;
            r.use_default_scene = true;
            const int code = cmd_render(r);
            check_stdout();
            return code;
        }
        const std::string command = args.next();
        int code = 0;
        if (command == "render") {
            code = cmd_render(parse_render(args));
        } else if (command == "info") {
            code = cmd_info(args);
        } else if (command == "diff") {
            code = cmd_diff(args);
        } else if (command == "explain") {
            code = cmd_explain(std::vector<std::string>(argv.begin() + 1, argv.end()));
        } else if (command == "--help" || command == "-h" || command == "help") {
            std::fputs(command_usage(args.done() ? "" : args.next()).c_str(), stdout);
        } else if (command == "--version") {
            std::printf("raylanes 0.1.0\nisa: %s\n", simd::isa_report().c_str());
        } else if (looks_like_scene(command)) {
            // `raylanes SCENE.json ...` is `raylanes render SCENE.json ...`.
            Args render_args(argv);
            code = cmd_render(parse_render(render_args));
        } else {
            throw unknown_command(command);
        }
        check_stdout();
        return code;
    } catch (const Error& e) {
        return report_error(e.exit_code(), e.what());
    } catch (const std::bad_alloc&) {
        return report_error(1, "out of memory");
    } catch (const std::exception& e) {
        return report_error(1, e.what());
    }
}

}  // namespace rt::app
