// The wavefront's binning of mixed packets and its primary rays traced straight from the camera:
// binning is a stable permutation of the slots it is given, shading reads rays through it, and
// renders keep every ray and bit, whether a camera packet is shaded in place or queued.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "core/frame_memory.h"
#include "render/bin.h"
#include "render/queue.h"
#include "render/renderer.h"
#include "render/wavefront.h"
#include "scene/load.h"
#include "scene/shading_normals.h"
#include "simd/isa.h"

namespace {

/// A ray whose every field is derived from `id` (so a moved ray can be recognised).
rt::PathRay<float> ray_of(int id) {
    rt::PathRay<float> r{};
    const float f = float(id);
    r.ray.org = {f, f + 0.25f, f + 0.5f};
    r.ray.dir = {-f, 2 * f, 0.125f * f};
    r.weight = {f / 64, f / 32, f / 16};
    r.medium = {f * 3, f * 5, f * 7};
    r.pixel = 1000 + id;
    return r;
}

void check_ray(const rt::PathRay<float>& r, int id) {
    const rt::PathRay<float> e = ray_of(id);
    INFO("ray " << id);
    CHECK(r.ray.org.x == e.ray.org.x);
    CHECK(r.ray.org.y == e.ray.org.y);
    CHECK(r.ray.org.z == e.ray.org.z);
    CHECK(r.ray.dir.x == e.ray.dir.x);
    CHECK(r.ray.dir.y == e.ray.dir.y);
    CHECK(r.ray.dir.z == e.ray.dir.z);
    CHECK(r.weight.x == e.weight.x);
    CHECK(r.weight.y == e.weight.y);
    CHECK(r.weight.z == e.weight.z);
    CHECK(r.medium.x == e.medium.x);
    CHECK(r.medium.y == e.medium.y);
    CHECK(r.medium.z == e.medium.z);
    CHECK(r.pixel == e.pixel);
}

/// Index of the first float whose bits differ, or -1.
long first_difference(const rt::Image& a, const rt::Image& b) {
    if (a.rgb.size() != b.rgb.size()) return 0;
    for (std::size_t i = 0; i < a.rgb.size(); ++i)
        if (std::memcmp(&a.rgb[i], &b.rgb[i], sizeof(float)) != 0) return long(i);
    return -1;
}

/// One thread, `tile` x `tile` tiles (0: the default size).
rt::RenderResult render(const rt::Scene& scene, rt::Mode mode, rt::simd::Isa isa, int tile = 0) {
    rt::RenderOptions o;
    o.mode = mode;
    o.isa = isa;
    o.threads = 1;
    if (tile != 0) o.tile_size = tile;
    return rt::render(scene, o);
}

/// `scene` at 40x30 in packet and wavefront mode at every ISA this CPU runs: the same image bits,
/// and per depth the same rays and shadow rays; `more(isa, wavefront)` adds checks of its own.
template <class More>
void check_small_frame_matches_packet(const rt::Scene& scene, More more) {
    rt::Scene small = scene;
    small.camera.width = 40;
    small.camera.height = 30;
    for (rt::simd::Isa isa : rt::simd::built_isas()) {
        if (!rt::simd::cpu_supports(isa)) continue;
        INFO("isa " << rt::simd::isa_name(isa));
        const rt::RenderResult p = render(small, rt::Mode::packet, isa);
        const rt::RenderResult wf = render(small, rt::Mode::wavefront, isa);
        CHECK(first_difference(p.image, wf.image) == -1);
        REQUIRE(wf.counters.bounces.size() == p.counters.bounces.size());
        for (std::size_t d = 0; d < p.counters.bounces.size(); ++d) {
            INFO("depth " << d);
            CHECK(wf.counters.bounces[d].rays == p.counters.bounces[d].rays);
            CHECK(wf.counters.bounces[d].shadow_rays == p.counters.bounces[d].shadow_rays);
        }
        more(isa, wf);
    }
}

}  // namespace

TEST_CASE("binning a subset of a chunk is a stable permutation of that subset", "[wave][bin]") {
    constexpr int count = 512;
    constexpr std::size_t keys = 7;
    std::mt19937 gen(7);
    INFO("seed 7");
    std::vector<std::int32_t> key(count);
    std::vector<int> slots;
    for (int i = 0; i < count; ++i) {
        key[std::size_t(i)] = std::int32_t(gen() % keys);
        if (gen() % 3 == 0) slots.push_back(i);  // the mixed packets' slots, ascending
    }
    REQUIRE(slots.size() > 100);
    std::vector<int> offsets;
    std::vector<std::int32_t> order(count + 1, -1);
    rt::bin_by_key(key.data(), keys, slots, offsets, order.data());
    CHECK(order[slots.size()] == -1);  // nothing written past the listed slots

    // Each listed slot appears exactly once, in a stable sort of the list by key.
    std::vector<int> expected = slots;
    std::stable_sort(expected.begin(), expected.end(),
                     [&](int a, int b) { return key[std::size_t(a)] < key[std::size_t(b)]; });
    std::vector<int> seen(count, 0);
    for (std::size_t k = 0; k < slots.size(); ++k) {
        INFO("position " << k);
        CHECK(order[k] == expected[k]);
        if (k > 0) CHECK(key[std::size_t(order[k - 1])] <= key[std::size_t(order[k])]);
        REQUIRE(order[k] >= 0);
        REQUIRE(order[k] < count);
        ++seen[std::size_t(order[k])];
    }
    for (int i = 0; i < count; ++i) {
        const bool listed = std::binary_search(slots.begin(), slots.end(), i);
        INFO("chunk slot " << i);
        CHECK(seen[std::size_t(i)] == (listed ? 1 : 0));
    }
    // offsets[k] ends bin k, counting only the listed slots.
    int end = 0;
    for (std::size_t k = 0; k < keys; ++k) {
        end += int(std::count_if(slots.begin(), slots.end(), [&](int s) { return key[std::size_t(s)] == std::int32_t(k); }));
        CHECK(offsets[k] == end);
    }
}

TEST_CASE("binning no slots writes nothing", "[wave][bin]") {
    const std::vector<std::int32_t> key(16, 1);
    std::vector<int> offsets;
    std::vector<std::int32_t> order(16, -1);
    rt::bin_by_key(key.data(), 3, {}, offsets, order.data());
    CHECK(std::count(order.begin(), order.end(), -1) == 16);
}

TEST_CASE("gather_rays reads every field of the rays at the given slots", "[wave][queue]") {
    rt::RayQueue q;
    q.reserve(64);
    for (int i = 0; i < 64; ++i) rt::store_rays<float>(q, i, ray_of(i));
    // Width 1 here; the SIMD widths run the same gather through the renders below.
    for (const int slot : {0, 17, 63, 5}) check_ray(rt::gather_rays<float>(q, slot), slot);
}

TEST_CASE("primary rays traced from the camera: edge packets, mixed packets, same rays and bits as packet mode",
          "[wave][render]") {
    // 45 x 27 pixels: no block width or height divides it, so every tile row ends in a partial
    // packet; the showcase's many materials side by side make mixed-material packets.
    for (const char* file : {"/scenes/showcase.json", "/scenes/bench/glass_heavy.json"}) {
        rt::Scene scene = rt::load_scene_file(std::string(RT_SOURCE_DIR) + file);
        scene.camera.width = 45;
        scene.camera.height = 27;
        scene.render.samples = 4;
        for (rt::simd::Isa isa : rt::simd::built_isas()) {
            if (!rt::simd::cpu_supports(isa)) continue;
            INFO(file << " isa " << rt::simd::isa_name(isa));
            const rt::RenderResult p = render(scene, rt::Mode::packet, isa);
            const rt::RenderResult wf = render(scene, rt::Mode::wavefront, isa);
            CHECK(first_difference(p.image, wf.image) == -1);
            REQUIRE(wf.counters.bounces.size() >= 2);
            CHECK(wf.counters.bounces[0].rays == 45u * 27u * 4u);
            for (std::size_t d = 0; d < p.counters.bounces.size(); ++d) {
                INFO("depth " << d);
                CHECK(wf.counters.bounces[d].rays == p.counters.bounces[d].rays);
                CHECK(wf.counters.bounces[d].shadow_rays == p.counters.bounces[d].shadow_rays);
            }
            // Primary packets are issued whole, one per pixel block and sample, as in packet mode.
            CHECK(wf.counters.bounces[0].lanes_issued == p.counters.bounces[0].lanes_issued);
        }
    }
}

TEST_CASE("camera packets shaded in place: depth 1 filling past a chunk mid-tile keeps every ray and bit",
          "[wave][render]") {
    // Every camera packet of this scene is full and hits the one glass sphere, so none is queued:
    // each is shaded from registers and spawns two rays; in one 64 x 64 tile of 4 samples the
    // depth-1 queue passed a chunk many times while the camera loop ran, and was traced then.
    // Since full packets of spawned rays are traced at once (trace_full), those two rays are
    // (every lane of both is live), so the depth-1 queue stays empty here: this test now checks
    // rays and bits through trace_full, and no longer drives the camera loop's mid-tile flush.
    const rt::Scene scene = rt::load_scene_file(std::string(RT_SOURCE_DIR) + "/tests/data/wave/glass_wall.json");
    for (rt::simd::Isa isa : rt::simd::built_isas()) {
        if (!rt::simd::cpu_supports(isa)) continue;
        INFO("isa " << rt::simd::isa_name(isa));
        const rt::RenderResult p = render(scene, rt::Mode::packet, isa, 64);
        const rt::RenderResult wf = render(scene, rt::Mode::wavefront, isa, 64);
        CHECK(first_difference(p.image, wf.image) == -1);
        REQUIRE(wf.counters.bounces.size() >= 3);
        CHECK(wf.counters.bounces[0].rays == 64u * 64u * 4u);
        CHECK(wf.counters.bounces[1].rays > 3u * 512u);  // more than the queue's three chunks
        for (std::size_t d = 0; d < p.counters.bounces.size(); ++d) {
            INFO("depth " << d);
            CHECK(wf.counters.bounces[d].rays == p.counters.bounces[d].rays);
            CHECK(wf.counters.bounces[d].shadow_rays == p.counters.bounces[d].shadow_rays);
            // The shadow queue's time is taken out of the camera loop's: no stage goes negative.
            CHECK(wf.counters.bounces[d].seconds_intersect >= 0);
            CHECK(wf.counters.bounces[d].seconds_shadow >= 0);
        }
        CHECK(wf.counters.bounces[0].lanes_issued == p.counters.bounces[0].lanes_issued);
        CHECK(wf.counters.bounces[1].shadow_rays > 0u);  // glass casts none; what it shows does
    }
}

TEST_CASE("a one-bounce scene without reflections renders the same bits in place and queued", "[wave][render]") {
    // max_depth 0, one material, partly lit: every camera packet, edges included, is shaded in
    // the camera loop packet mode runs, and its shadow packets, all lit or partly, are traced at
    // once. Tile sizes 16 and 13: the second makes edge packets (partial masks).
    rt::Scene scene = rt::load_scene_file(std::string(RT_SOURCE_DIR) + "/scenes/assignment/03_blinn_phong_sphere.json");
    scene.camera.width = 80;
    scene.camera.height = 60;
    for (rt::simd::Isa isa : rt::simd::built_isas()) {
        if (!rt::simd::cpu_supports(isa)) continue;
        for (const int tile : {16, 13}) {
            INFO("isa " << rt::simd::isa_name(isa) << " tile " << tile);
            const rt::RenderResult p = render(scene, rt::Mode::packet, isa, tile);
            const rt::RenderResult wf = render(scene, rt::Mode::wavefront, isa, tile);
            CHECK(first_difference(p.image, wf.image) == -1);
            REQUIRE(!wf.counters.bounces.empty());
            CHECK(wf.counters.bounces[0].rays == p.counters.bounces[0].rays);
            CHECK(wf.counters.bounces[0].shadow_rays == p.counters.bounces[0].shadow_rays);
            CHECK(wf.counters.bounces[0].shadow_rays > 0u);
        }
    }
}

TEST_CASE("full packets of spawned rays are traced at once, and every ray they queue deeper is traced in its tile",
          "[wave][render]") {
    // glass_wall.json: every camera packet is full and hits the glass sphere, whose reflected
    // and refracted rays exist on every lane (Schlick's reflectance is >= 0.04 > min_weight;
    // entering glass never reflects totally), so every depth-1 packet is full: traced at once
    // from shading, never queued. The depth-1 queue therefore never holds a chunk, and the
    // binning stage never runs there: its time stays exactly 0. Deeper, partial packets (total
    // internal reflection inside the sphere) are queued two bounces below the chunk being
    // shaded, and must all be traced before the tile ends: every depth's rays and shadow rays
    // match packet mode's, and so does the image.
    const rt::Scene scene = rt::load_scene_file(std::string(RT_SOURCE_DIR) + "/tests/data/wave/glass_wall.json");
    for (rt::simd::Isa isa : rt::simd::built_isas()) {
        if (!rt::simd::cpu_supports(isa)) continue;
        for (const int tile : {64, 16}) {
            INFO("isa " << rt::simd::isa_name(isa) << " tile " << tile);
            const rt::RenderResult p = render(scene, rt::Mode::packet, isa, tile);
            const rt::RenderResult wf = render(scene, rt::Mode::wavefront, isa, tile);
            CHECK(first_difference(p.image, wf.image) == -1);
            REQUIRE(wf.counters.bounces.size() == p.counters.bounces.size());
            REQUIRE(wf.counters.bounces.size() >= 4);
            for (std::size_t d = 0; d < p.counters.bounces.size(); ++d) {
                INFO("depth " << d);
                CHECK(wf.counters.bounces[d].rays == p.counters.bounces[d].rays);
                CHECK(wf.counters.bounces[d].shadow_rays == p.counters.bounces[d].shadow_rays);
            }
            const rt::BounceStats& first = wf.counters.bounces[1];
            CHECK(first.rays == 2u * 64u * 64u * 4u);    // a reflected and a refracted ray per camera ray
            CHECK(first.lanes_issued == first.rays);      // all in full packets
            CHECK(first.seconds_compact == 0);            // never queued, so never binned
            CHECK(wf.counters.bounces[2].rays > 0u);
        }
    }
}

TEST_CASE("the queues below the camera take the stream traversal only over trees of 64 wide nodes or more", "[wave][stream]") {
    // stream_queues: more triangles than spheres (stream_scene) and at least stream_min_nodes = 64
    // nodes in the 8-wide tree. The tree is sized by hand here; only its node count is read.
    rt::Spheres spheres;
    rt::Triangles triangles;
    spheres.radius.assign(4, 1.f);
    triangles.material.assign(72, 0);
    rt::SceneData data;
    data.spheres = &spheres;
    data.triangles = &triangles;
    CHECK(rt::stream_min_nodes == 64u);
    data.wide.nodes.resize(5);  // 07_dielectric's tree: 4 spheres, 72 triangles, 5 nodes
    CHECK_FALSE(rt::stream_queues(data));
    data.wide.nodes.resize(63);
    CHECK_FALSE(rt::stream_queues(data));
    data.wide.nodes.resize(64);
    CHECK(rt::stream_queues(data));
    data.wide.nodes.resize(192);  // bunny_glass's tree
    CHECK(rt::stream_queues(data));
    spheres.radius.assign(72, 1.f);  // as many spheres as triangles: packets, whatever the tree
    CHECK_FALSE(rt::stream_queues(data));
    data.triangles = nullptr;
    CHECK_FALSE(rt::stream_queues(data));
}

TEST_CASE("07_dielectric's wavefront traces its deeper queues as packets and renders packet mode's bits", "[wave][stream]") {
    // 72 triangles and 4 spheres collapse into 5 wide nodes (raylanes info): below stream_min_nodes.
    const rt::Scene scene = rt::load_scene_file(std::string(RT_SOURCE_DIR) + "/scenes/assignment/07_dielectric.json");
    const rt::SceneData data = rt::make_scene_data(scene, 1);
    CHECK(data.wide.nodes.size() == 5u);
    CHECK(rt::stream_scene(data));
    CHECK_FALSE(rt::stream_queues(data));
    check_small_frame_matches_packet(scene, [](rt::simd::Isa, const rt::RenderResult&) {});
}

TEST_CASE("camera packets are binned with more than one material, and at 16 lanes only with more than one material type or shading normals", "[wave][camera]") {
    // bin_camera_packets: one material never bins; a scene of one material type (all phong)
    // bins at 4 and 8 lanes and shades in place at 16 (unless its triangles carry shading
    // normals); two types bin at every width.
    const auto phong = std::int32_t(rt::MaterialType::phong);
    const auto mirror = std::int32_t(rt::MaterialType::mirror);
    const auto glass = std::int32_t(rt::MaterialType::dielectric);
    rt::SceneData data;
    CHECK(rt::in_place_camera_lanes == 16);
    for (const int lanes : {1, 4, 8, 16}) CHECK_FALSE(rt::bin_camera_packets(data, lanes));  // no material
    data.materials.type = {phong};
    for (const int lanes : {1, 4, 8, 16}) CHECK_FALSE(rt::bin_camera_packets(data, lanes));
    data.materials.type = {phong, phong, phong};  // 09_no_supersampling's three materials
    CHECK(rt::bin_camera_packets(data, 4));
    CHECK(rt::bin_camera_packets(data, 8));
    CHECK_FALSE(rt::bin_camera_packets(data, 16));
    data.materials.type = {mirror, mirror};
    CHECK_FALSE(rt::bin_camera_packets(data, 16));
    data.materials.type = {phong, phong, mirror};  // the odd type last
    CHECK(rt::bin_camera_packets(data, 16));
    data.materials.type = {glass, phong};
    CHECK(rt::bin_camera_packets(data, 16));
    CHECK(rt::bin_camera_packets(data, 8));
    // One type, but triangles with shading normals (smooth_normals.json): binned at 16 lanes too.
    data.materials.type = {phong, phong};
    CHECK_FALSE(rt::bin_camera_packets(data, 16));
    rt::TriangleShadingNormals normals;
    data.shading_normals = &normals;  // none stored: as without
    CHECK_FALSE(rt::bin_camera_packets(data, 16));
    normals.smooth.assign(3, 0);
    CHECK(rt::bin_camera_packets(data, 16));
    CHECK(rt::bin_camera_packets(data, 8));
}

TEST_CASE("09_no_supersampling's wavefront renders packet mode's bits with its camera packets in place or binned", "[wave][camera]") {
    // Three phong materials (white wedges, red and blue spheres) on a black background: at 40x30
    // many camera packets mix a material with escaped rays or two materials. At 16 lanes they
    // are shaded in place (bounce 0 never runs the binning stage: its time stays exactly 0);
    // below, they are queued and binned. Either way the image, the rays and the shadow rays are
    // packet mode's.
    const rt::Scene scene = rt::load_scene_file(std::string(RT_SOURCE_DIR) + "/scenes/assignment/09_no_supersampling.json");
    const rt::SceneData data = rt::make_scene_data(scene, 1);
    REQUIRE(data.materials.type.size() == 3u);
    check_small_frame_matches_packet(scene, [](rt::simd::Isa isa, const rt::RenderResult& wf) {
        CHECK(wf.counters.bounces[0].rays == 40u * 30u);
        if (rt::simd::isa_lanes(isa) >= 16) CHECK(wf.counters.bounces[0].seconds_compact == 0);
        if (rt::simd::isa_lanes(isa) == 8) CHECK(wf.counters.bounces[0].seconds_compact > 0);
    });
}

TEST_CASE("a thread's queues that its tiles never push to stay unmade from tile to tile", "[wave][queue]") {
    // 02_triangle: one material, max_depth 0, no lights. No camera ray is queued, none is
    // spawned and no shadow ray is cast, so three tiles in a row on one thread's queues make no
    // ray queue, size nothing for binning, and the stand-in for the unused queues stays empty
    // and unsized (it is made once per thread, not once per tile). Every stretch of each tile
    // is booked to depth 0's intersect stage; no other stage runs.
    const rt::Scene scene = rt::load_scene_file(std::string(RT_SOURCE_DIR) + "/scenes/assignment/02_triangle.json");
    const rt::SceneData data = rt::make_scene_data(scene, 1);
    REQUIRE(data.render.max_depth == 0);
    REQUIRE(data.materials.type.size() == 1u);
    rt::WavefrontQueues q;
    q.prepare(int(data.lights.size()));
    rt::RenderCounters counters;
    rt::FilmTile film;
    const int tiles[3][4] = {{0, 0, 16, 16}, {16, 0, 16, 16}, {32, 16, 8, 14}};
    for (const auto& t : tiles) {
        film.reset(t[0], t[1], t[2], t[3]);
        rt::Wavefront<float>(data, film, counters, q).render_tile();
        CHECK(q.depth.empty());
        CHECK(q.unused.size == 0);
        CHECK(q.unused.capacity == 0);
        CHECK_FALSE(q.binning);
        CHECK_FALSE(q.camera);
        CHECK(q.shadow.size == 0);
    }
    REQUIRE(!counters.bounces.empty());
    const rt::BounceStats& b = counters.bounces[0];
    CHECK(b.rays == 16u * 16u + 16u * 16u + 8u * 14u);  // 624 camera rays, one sample each
    CHECK(b.shadow_rays == 0u);
    CHECK(b.seconds_intersect > 0);
    CHECK(b.seconds_shade == 0);
    CHECK(b.seconds_compact == 0);
    CHECK(b.seconds_shadow == 0);
}

namespace {

/// A camera sink that records what the camera loop hands it (trace_camera_packets).
class RecordingSink final : public rt::CameraSink<float> {
public:
    explicit RecordingSink(bool bins) : rt::CameraSink<float>(bins) {}
    void queue(const rt::PathRay<float>&, const rt::Hit<float>&, const bool&) override { ++queued; }
    void spawn(const rt::PathRay<float>& rays, const bool& keep) override {
        ++spawned;
        if (keep) ++live;
        if (rays.medium.x > 0 || rays.medium.y > 0 || rays.medium.z > 0) ++in_medium;
    }
    int queued = 0, spawned = 0, live = 0, in_medium = 0;
};

}  // namespace

TEST_CASE("the camera loop shades a coherent packet where it is traced and hands on only the rays it spawns",
          "[wave][camera]") {
    // glass_wall.json, one 16 x 16 tile of 4 samples at width 1 (every packet full and of one
    // material: coherent whether the sink bins or not): 1024 camera rays, each hitting the clear
    // glass sphere (attenuation 0), so each spawns a reflected and a refracted ray, both live
    // (Schlick's R >= 0.04 and 1 - R above min_weight; entering never reflects totally): 2048
    // calls to spawn, every one live, none in a medium; glass casts no shadow ray at depth 0, and
    // nothing is queued. The same for a sink that bins (the wavefront's) and one that does not
    // (packet mode's): one loop, one answer.
    const rt::Scene scene = rt::load_scene_file(std::string(RT_SOURCE_DIR) + "/tests/data/wave/glass_wall.json");
    const rt::SceneData data = rt::make_scene_data(scene, 1);
    for (const bool bins : {false, true}) {
        INFO("bins " << bins);
        rt::RenderCounters counters;
        counters.at(data.render.max_depth + 1);
        rt::FilmTile film;
        film.reset(24, 24, 16, 16);
        RecordingSink sink(bins);
        rt::trace_camera_packets<float>(data, film, counters, sink);
        CHECK(sink.queued == 0);
        CHECK(sink.spawned == 2 * 1024);
        CHECK(sink.live == 2 * 1024);
        CHECK(sink.in_medium == 0);
        CHECK(counters.bounces[0].rays == 1024u);
        CHECK(counters.bounces[0].lanes_issued == 1024u);
        CHECK(counters.bounces[0].shadow_rays == 0u);
        CHECK(counters.bounces[1].rays == 0u);  // depth 1 is the sink's, not the loop's
    }
}

TEST_CASE("a thread whose tiles queue no camera packet and spawn no ray never sizes its deeper queues or its shadow queue",
          "[wave][queue]") {
    // 03_blinn_phong_sphere: one material (phong, km 0: it reflects nothing), one point light;
    // its max_depth 0, and 2. Every camera packet is shaded in the camera loop, whose shadow
    // packets are traced at once (packet mode's ShadowsAtOnce), and none spawns a ray, so the
    // wavefront's shadow queue is never pushed to and no queue is ever made, nor binning's arrays
    // sized, whatever max_depth allows; no time is booked to the shadow stage, while the tiles
    // cast shadow rays.
    rt::Scene scene = rt::load_scene_file(std::string(RT_SOURCE_DIR) + "/scenes/assignment/03_blinn_phong_sphere.json");
    for (const int max_depth : {0, 2}) {
        INFO("max_depth " << max_depth);
        scene.render.max_depth = max_depth;
        const rt::SceneData data = rt::make_scene_data(scene, 1);
        REQUIRE(data.materials.type.size() == 1u);
        rt::WavefrontQueues q;
        q.prepare(int(data.lights.size()));
        rt::RenderCounters counters;
        rt::FilmTile film;
        const int tiles[2][4] = {{184, 134, 16, 16}, {200, 134, 16, 16}};  // on the sphere, at the image's centre
        for (const auto& t : tiles) {
            film.reset(t[0], t[1], t[2], t[3]);
            rt::Wavefront<float>(data, film, counters, q).render_tile();
            CHECK(q.shadow.capacity == 0);
            CHECK(q.shadow.size == 0);
            CHECK(q.depth.empty());
            CHECK_FALSE(q.binning);
            CHECK(q.arena.blocks() == 0u);
        }
        const rt::BounceStats& b = counters.bounces[0];
        CHECK(b.rays == 2u * 16u * 16u * 4u);
        CHECK(b.shadow_rays > 0u);
        CHECK(b.seconds_shadow == 0);
        CHECK(counters.bounces[1].rays == 0u);
    }
}

TEST_CASE("a wavefront tile's stage times add up to no more than the thread's time in its tiles", "[wave][stats]") {
    // The stages are laps of one clock inside each tile: each stretch is booked to one stage,
    // once, so their sum over every depth cannot exceed the wall time the renderer measured
    // around the same tiles (ThreadTime::busy_seconds), and is > 0.
    for (const char* file : {"/scenes/assignment/03_blinn_phong_sphere.json", "/scenes/showcase.json"}) {
        rt::Scene scene = rt::load_scene_file(std::string(RT_SOURCE_DIR) + file);
        scene.camera.width = 48;
        scene.camera.height = 40;
        scene.render.samples = 1;
        for (rt::simd::Isa isa : rt::simd::built_isas()) {
            if (!rt::simd::cpu_supports(isa)) continue;
            INFO(file << " isa " << rt::simd::isa_name(isa));
            const rt::RenderResult r = render(scene, rt::Mode::wavefront, isa);
            double staged = 0;
            for (const rt::BounceStats& b : r.counters.bounces)
                staged += b.seconds_intersect + b.seconds_shade + b.seconds_compact + b.seconds_shadow;
            REQUIRE(r.thread_times.size() == 1u);
            CHECK(staged > 0);
            CHECK(staged <= r.thread_times[0].busy_seconds);
        }
    }
}

TEST_CASE("a frame arena carves 64-byte aligned pieces from one 2 MiB block and opens another when full", "[wave][arena]") {
    constexpr std::size_t mib = std::size_t(1) << 20;
    {
        rt::FrameArena arena;
        CHECK(arena.blocks() == 0u);
        char* a = static_cast<char*>(arena.take(100));  // rounded up to 128 bytes
        char* b = static_cast<char*>(arena.take(10));   // 64
        char* c = static_cast<char*>(arena.take(64));
        CHECK(arena.blocks() == 1u);
        CHECK(reinterpret_cast<std::uintptr_t>(a) % (2 * mib) == 0);  // a frame block: on a huge page
        CHECK(b == a + 128);
        CHECK(c == a + 192);
        // 2 MiB - 256 bytes are left: a piece of 2 MiB - 256 fits, one more byte does not.
        char* d = static_cast<char*>(arena.take(2 * mib - 256));
        CHECK(d == a + 256);
        CHECK(arena.blocks() == 1u);
        char* e = static_cast<char*>(arena.take(1));
        CHECK(arena.blocks() == 2u);
        CHECK(reinterpret_cast<std::uintptr_t>(e) % (2 * mib) == 0);
        // A piece larger than a block gets a block of its own, rounded up to whole 2 MiB pages.
        char* f = static_cast<char*>(arena.take(3 * mib));
        CHECK(arena.blocks() == 3u);
        f[3 * mib - 1] = 1;  // all of it is there
        CHECK_THROWS_AS(arena.take(std::size_t(1) << 50), std::bad_alloc);
        CHECK(arena.blocks() == 3u);
    }
    // Its three blocks went back to the kept ones, the newest there (frame_blocks_kept is 4).
    CHECK(rt::frame_blocks_held() >= 3);
}

TEST_CASE("a thread's wavefront queues but the shadow queue are carved from one frame block, each sized once", "[wave][arena]") {
    // showcase: mixed materials, reflections and refractions, two lights: every queue of the
    // thread is used. Queue arrays are padded to 16 lanes plus one packet: a depth queue's
    // 3 x 512 rays take 1552 elements per field (6208 bytes, a multiple of 64), a chunk's 512
    // hits 528 (2112 bytes), so within the arena an array follows the one before, end to end.
    rt::Scene scene = rt::load_scene_file(std::string(RT_SOURCE_DIR) + "/scenes/showcase.json");
    const rt::SceneData data = rt::make_scene_data(scene, 1);
    REQUIRE(data.render.max_depth >= 2);
    rt::WavefrontQueues q;
    q.prepare(int(data.lights.size()));
    rt::RenderCounters counters;
    rt::FilmTile film;
    // The depth-1 queue is made when a camera ray first spawns one: the tile at the image's
    // centre, on the showcase's mirror and glass, does.
    const int tiles[3][4] = {{0, 0, 32, 32}, {200, 100, 32, 32}, {304, 164, 32, 32}};
    for (const auto& t : tiles) {
        film.reset(t[0], t[1], t[2], t[3]);
        rt::Wavefront<float>(data, film, counters, q).render_tile();
    }
    REQUIRE(counters.bounces.size() >= 2u);
    REQUIRE(counters.bounces[1].rays > 0u);
    REQUIRE(q.depth.size() >= 2u);
    CHECK(q.arena.blocks() == 1u);
    const rt::RayQueue& d1 = *q.depth[1];
    CHECK(d1.capacity == 1536);
    CHECK(d1.oy.data() == d1.ox.data() + 1552);
    CHECK(reinterpret_cast<const char*>(d1.pixel.data()) == reinterpret_cast<const char*>(d1.ox.data()) + 12 * 6208);
    CHECK(q.hits.prim.data() == reinterpret_cast<const std::int32_t*>(q.hits.t.data() + 528));  // 512 hits: 528
    CHECK(q.shadow.capacity == 512);  // the shadow queue has memory of its own
    // Another scene's light count keeps the shadow queue where it is (no second sizing).
    const float* shadow_ox = q.shadow.ox.data();
    q.prepare(int(data.lights.size()) + 1);
    CHECK(q.shadow.ox.data() == shadow_ox);
    CHECK(q.shadow.size == 0);
    CHECK(q.arena.blocks() == 1u);
}

TEST_CASE("a queue sized without an arena owns zeroed memory", "[wave][arena]") {
    rt::ShadowQueue q;
    q.reserve(40);  // padded to 48, plus 16 of slack
    CHECK(q.ox.capacity() == 64u);
    CHECK(reinterpret_cast<std::uintptr_t>(q.ox.data()) % 64 == 0);
    for (std::size_t i = 0; i < 64; ++i) CHECK(q.pixel[i] == 0);
}
