// Tile sources (what MPI ranks use to share a frame): tiles rendered apart compose the frame, byte for byte.
#include <catch2/catch.hpp>

#include <atomic>
#include <cstring>
#include <mutex>
#include <set>

#include "render/renderer.h"
#include "scene/load.h"

namespace {

/// The showcase scene at 77x45 (not a multiple of the tile size), 4 samples.
rt::Scene small_showcase() {
    rt::Scene scene = rt::load_scene_file(RT_SOURCE_DIR "/scenes/showcase.json");
    scene.camera.width = 77;
    scene.camera.height = 45;
    scene.render.samples = 4;
    return scene;
}

/// Renders only the tiles `keep` accepts, handed out in grid order by a shared counter.
template <class Keep>
rt::RenderResult render_tiles(const rt::Scene& scene, rt::Mode mode, int threads, Keep keep, int tiles) {
    rt::RenderOptions o;
    o.mode = mode;
    o.isa = rt::simd::best_isa();
    o.threads = threads;
    std::atomic<int> next{0};
    o.next_tile = [&](int) {
        for (int t = next.fetch_add(1); t < tiles; t = next.fetch_add(1))
            if (keep(t)) return t;
        return -1;
    };
    return rt::render(scene, o);
}

}  // namespace

TEST_CASE("tiles rendered by two tile sources compose the one-process image bit for bit", "[distributed][render]") {
    const rt::Scene scene = small_showcase();
    const int ts = rt::RenderOptions{}.tile_size, tiles_x = (77 + ts - 1) / ts, tiles = tiles_x * ((45 + ts - 1) / ts);
    for (const rt::Mode mode : {rt::Mode::scalar, rt::Mode::packet, rt::Mode::wavefront}) {
        CAPTURE(rt::mode_name(mode));
        rt::RenderOptions o;
        o.mode = mode;
        o.isa = rt::simd::best_isa();
        o.threads = 2;
        const rt::Image whole = rt::render(scene, o).image;
        const auto even = [](int t) { return t % 2 == 0; };
        const rt::RenderResult a = render_tiles(scene, mode, 2, even, tiles);
        const rt::RenderResult b = render_tiles(scene, mode, 1, [&](int t) { return !even(t); }, tiles);
        REQUIRE(a.image.rgb.size() == whole.rgb.size());
        REQUIRE(b.image.rgb.size() == whole.rgb.size());
        long mismatches = 0, nonzero_outside = 0;
        for (int y = 0; y < 45; ++y) {
            for (int x = 0; x < 77; ++x) {
                const int tile = (y / ts) * tiles_x + x / ts;
                const rt::Image& mine = even(tile) ? a.image : b.image;
                const rt::Image& other = even(tile) ? b.image : a.image;
                for (int c = 0; c < 3; ++c) {
                    const std::size_t i = std::size_t(3) * std::size_t(y * 77 + x) + std::size_t(c);
                    if (std::memcmp(&mine.rgb[i], &whole.rgb[i], sizeof(float)) != 0) ++mismatches;
                    if (other.rgb[i] != 0.f) ++nonzero_outside;
                }
            }
        }
        CHECK(mismatches == 0);
        CHECK(nonzero_outside == 0);
        std::uint64_t rays_whole = 0, rays_split = 0;
        for (const rt::BounceStats& s : rt::render(scene, o).counters.bounces) rays_whole += s.rays + s.shadow_rays;
        for (const rt::RenderResult* r : {&a, &b})
            for (const rt::BounceStats& s : r->counters.bounces) rays_split += s.rays + s.shadow_rays;
        CHECK(rays_split == rays_whole);
    }
}

TEST_CASE("a tile source is asked by threads 0..threads-1 and a value outside the grid ends the render",
          "[distributed][render]") {
    const rt::Scene scene = small_showcase();
    rt::RenderOptions o;
    o.mode = rt::Mode::wavefront;
    o.isa = rt::simd::best_isa();
    o.threads = 3;
    std::mutex m;
    std::set<int> callers;
    int handed = 0;
    o.next_tile = [&](int thread) {
        const std::lock_guard<std::mutex> lock(m);
        callers.insert(thread);
        return handed < 2 ? handed++ : 1000000;  // two tiles, then a value past the grid
    };
    const rt::RenderResult r = rt::render(scene, o);
    CHECK(handed == 2);
    REQUIRE(!callers.empty());
    CHECK(*callers.begin() >= 0);
    CHECK(*callers.rbegin() <= 2);
    // Tiles 0 and 1 are the first 32 columns of the first 16 rows; nothing else was rendered.
    long lit_outside = 0;
    for (int y = 0; y < 45; ++y)
        for (int x = 0; x < 77; ++x)
            if ((y >= 16 || x >= 32) && r.image.rgb[std::size_t(3) * std::size_t(y * 77 + x)] != 0.f) ++lit_outside;
    CHECK(lit_outside == 0);
    CHECK(r.image.rgb[0] + r.image.rgb[1] + r.image.rgb[2] > 0.f);
}
