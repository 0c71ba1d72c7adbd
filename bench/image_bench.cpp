// Writing the picture: tonemap and PNG/PPM encoding of a 1920x1080 render of scenes/showcase.json
// at 1 sample (docs/benchmarks.md, "Writing the picture"). The frame is rendered once; each
// iteration encodes it as `raylanes render -o` does (encode_image: tonemap, filter, deflate).
// bytes/s are of the 8-bit image (1920 * 1080 * 3 bytes); the label gives the file's size.
// BM_EncodeRgb8_png starts from the 8-bit pixels, as the CLI does now that the rendering threads tonemap.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "image/image.h"
#include "image/png.h"
#include "render/renderer.h"
#include "scene/load.h"

namespace {

struct Frame {
    rt::Image image;
    rt::Tonemap tonemap = rt::Tonemap::clamp;
    std::string error;
};

const Frame& showcase_1080p() {
    static const Frame frame = [] {
        Frame f;
        try {
            rt::Scene scene = rt::load_scene_file("scenes/showcase.json");
            scene.camera.width = 1920;
            scene.camera.height = 1080;
            scene.render.samples = 1;
            f.tonemap = scene.render.tonemap;
            f.image = rt::render(scene, rt::RenderOptions{}).image;
        } catch (const std::exception& ex) {
            f.error = ex.what();
        }
        return f;
    }();
    return frame;
}

/// encode_image of the frame to a file named `name` (its extension picks the format).
void BM_Encode(benchmark::State& state, const char* name) {
    const Frame& f = showcase_1080p();
    if (!f.error.empty()) {
        state.SkipWithError(f.error.c_str());
        return;
    }
    std::size_t size = 0;
    for (auto _ : state) {
        const std::vector<std::uint8_t> bytes = rt::encode_image(name, f.image, f.tonemap);
        size = bytes.size();
        benchmark::DoNotOptimize(bytes.data());
    }
    state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(f.image.rgb.size()));
    state.SetLabel("showcase 1920x1080, " + std::to_string(size) + " bytes");
}

/// What `raylanes render -o x.png` does since the rendering threads tonemap (docs/benchmarks.md,
/// "frames, session 5"): the PNG of 8-bit pixels made beforehand (filter, deflate, chunks).
void BM_EncodeRgb8_png(benchmark::State& state) {
    const Frame& f = showcase_1080p();
    if (!f.error.empty()) {
        state.SkipWithError(f.error.c_str());
        return;
    }
    const std::vector<std::uint8_t> rgb8 = rt::to_8bit(f.image, f.tonemap);
    std::size_t size = 0;
    for (auto _ : state) {
        const std::vector<std::uint8_t> bytes = rt::encode_png_rgb8(rgb8.data(), f.image.width, f.image.height);
        size = bytes.size();
        benchmark::DoNotOptimize(bytes.data());
    }
    state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(rgb8.size()));
    state.SetLabel("showcase 1920x1080, " + std::to_string(size) + " bytes");
}

/// The tonemap alone (float film to 8-bit RGB, one thread).
void BM_Tonemap(benchmark::State& state) {
    const Frame& f = showcase_1080p();
    if (!f.error.empty()) {
        state.SkipWithError(f.error.c_str());
        return;
    }
    std::vector<std::uint8_t> out(f.image.rgb.size());
    for (auto _ : state) {
        rt::to_8bit(f.image.rgb.data(), f.image.rgb.size(), f.tonemap, out.data());
        benchmark::DoNotOptimize(out.data());
    }
    state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(out.size()));
}

BENCHMARK_CAPTURE(BM_Encode, png_1080p, "out.png")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Encode, ppm_1080p, "out.ppm")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_EncodeRgb8_png)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Tonemap)->Unit(benchmark::kMillisecond);

}  // namespace
