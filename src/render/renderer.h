// The renderer: tiles handed to threads, each tile rendered by the chosen mode and ISA's kernels.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "image/image.h"
#include "render/kernels.h"
#include "render/scene_data.h"
#include "scene/scene.h"

namespace rt {

/// A window of the image: pixels x0 <= x < x1, y0 <= y < y1 (`--crop`).
struct PixelWindow {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

struct RenderOptions {
    Mode mode = Mode::wavefront;
    simd::Isa isa = simd::Isa::scalar;  ///< resolved (never "auto"); ignored in scalar mode (width 1)
    int threads = 1;
    int tile_size = 16;
    /// Called now and then from the rendering threads with the share of tiles done (0..1).
    std::function<void(double)> progress;
    /// When set, used instead of building the kernel view (and BVH) of the scene again; it must
    /// have been made from the same scene with the same render settings and camera.
    const SceneData* prebuilt = nullptr;
    /// When set, hands out the tiles instead of the internal counter: called by rendering thread
    /// `thread` (0..threads-1) for its next tile, an index into the row-major grid of tile_size
    /// tiles; a value outside the grid means no more. Several processes can share one frame this
    /// way (docs/distributed.md); pixels of tiles not handed out stay 0.
    std::function<int(int thread)> next_tile;
    /// When set, only the tiles that overlap this window are rendered; the other pixels stay 0.
    /// Pixels depend only on their own position and samples, so the window's pixels are the
    /// full render's (the CLI cuts them out: `--crop`).
    std::optional<PixelWindow> window;
    /// When set (and `next_tile` is not), the rendering threads also tonemap each finished tile
    /// into RenderResult::rgb8 with this curve, so an 8-bit image is ready when the render ends
    /// instead of being made by one thread after it (docs/benchmarks.md, "frames, session 5").
    std::optional<Tonemap> rgb8;
    /// With `rgb8` (and no `next_tile`), false makes only the 8-bit image: RenderResult::image
    /// gets its size but no pixels, so a frame written as PNG or PPM never allocates nor touches
    /// the float image (12 bytes a pixel; docs/benchmarks.md, "Small frames and two threads,
    /// session 9"). Without `rgb8`, or with `next_tile`, the float image is always made.
    bool float_image = true;
};

/// What one rendering thread did (`--stats` "per_thread"): tiles rendered, wall seconds spent
/// inside them, and the CPU seconds the thread ran from its first tile request to its last.
struct ThreadTime {
    int tiles = 0;
    double busy_seconds = 0;
    double cpu_seconds = 0;
};

/// 8-bit pixel storage that large-page allocates and does not zero on resize (every byte is
/// written by the tile that owns it).
using Rgb8Vector = std::vector<std::uint8_t, DefaultInitAllocator<std::uint8_t>>;

struct RenderResult {
    Image image;
    RenderCounters counters;
    simd::Isa isa = simd::Isa::scalar;  ///< the kernels actually used
    int lanes = 1;
    double seconds = 0;        ///< rendering, BVH build excluded
    double build_seconds = 0;  ///< BVH build
    /// With RenderOptions::rgb8: to_8bit(image, *options.rgb8), the same bytes, row-major (also
    /// when RenderOptions::float_image left `image.rgb` empty); empty otherwise.
    Rgb8Vector rgb8;
    std::vector<ThreadTime> thread_times;  ///< one per rendering thread, in thread order
};

/// Renders `scene` (its camera size and render settings as given). The image is the same,
/// byte for byte, for every mode, ISA and thread count.
[[nodiscard]] RenderResult render(const Scene& scene, const RenderOptions& options);

[[nodiscard]] const char* mode_name(Mode mode);

}  // namespace rt
