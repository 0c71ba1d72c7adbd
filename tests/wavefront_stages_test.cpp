// The wavefront's parts in isolation: the queues' field lists, the binning stage's order, primary
// ray generation, and the stage times a wavefront render reports.
#include <catch2/catch.hpp>

#include <algorithm>
#include <random>
#include <vector>

#include "render/bin.h"
#include "render/primary.h"
#include "render/queue.h"
#include "render/renderer.h"
#include "scene/load.h"
#include "simd/isa.h"

namespace {

// The tests walk the queues' own field lists, so a field added to a list is tested here too.
#define RT_TEST_FILL(type, name, member) r.member = type(1000 * ray + 10 * field++ + 7);
#define RT_TEST_CHECK(type, name, member)                        \
    {                                                             \
        INFO("ray " << ray << " field " #member);                  \
        CHECK(r.member == type(1000 * ray + 10 * field++ + 7));   \
    }
#define RT_TEST_CAPACITY(type, name, member) \
    CHECK(q.name.capacity() >= std::size_t(n)); \
    ++arrays;

/// Sets every field of `r` to a value unique to (ray, field); returns how many fields there are.
int fill_fields(rt::PathRay<float>& r, int ray) {
    int field = 0;
    RT_PATH_RAY_FIELDS(RT_TEST_FILL)
    return field;
}
int fill_fields(rt::ShadowRay<float>& r, int ray) {
    int field = 0;
    RT_SHADOW_RAY_FIELDS(RT_TEST_FILL)
    return field;
}

/// Checks every field of `r` holds what fill_fields(r, ray) put there.
void check_fields(const rt::PathRay<float>& r, int ray) {
    int field = 0;
    RT_PATH_RAY_FIELDS(RT_TEST_CHECK)
}
void check_fields(const rt::ShadowRay<float>& r, int ray) {
    int field = 0;
    RT_SHADOW_RAY_FIELDS(RT_TEST_CHECK)
}

/// How many arrays `q` has, checking each holds `n` rays.
int arrays_of(const rt::RayQueue& q, int n) {
    int arrays = 0;
    RT_PATH_RAY_FIELDS(RT_TEST_CAPACITY)
    return arrays;
}
int arrays_of(const rt::ShadowQueue& q, int n) {
    int arrays = 0;
    RT_SHADOW_RAY_FIELDS(RT_TEST_CAPACITY)
    return arrays;
}

rt::PathRay<float> load(const rt::RayQueue& q, int i) { return rt::load_ray<float>(q, i); }
rt::ShadowRay<float> load(const rt::ShadowQueue& q, int i) { return rt::load_shadow<float>(q, i); }

/// Pushes 50 rays with distinct fields, every third one dropped, then reads each kept one back.
template <class Queue, class Rays>
void push_then_read_back(int expected_fields) {
    Queue q;
    q.reserve(64);
    CHECK(q.capacity == 64);
    CHECK(q.size == 0);
    CHECK(arrays_of(q, 64) == expected_fields);
    CHECK(Queue::fields == expected_fields);

    std::vector<int> kept;
    for (int i = 0; i < 50; ++i) {
        Rays r{};
        CHECK(fill_fields(r, i) == expected_fields);
        const bool keep = i % 3 != 2;
        CHECK(rt::push(q, r, keep) == (keep ? 1 : 0));
        if (keep) kept.push_back(i);
    }
    REQUIRE(q.size == int(kept.size()));
    for (int slot = 0; slot < q.size; ++slot) {
        const Rays r = load(q, slot);
        CHECK(r.ray.t_min == 0.f);
        check_fields(r, kept[std::size_t(slot)]);
    }
    // A store writes every field at a slot without moving `size`.
    Rays r{};
    fill_fields(r, 77);
    rt::store_rays<float>(q, 60, r);
    CHECK(q.size == int(kept.size()));
    check_fields(load(q, 60), 77);
}

}  // namespace

TEST_CASE("every field of the path-ray list survives a push and a read back", "[wavefront][queue]") {
    push_then_read_back<rt::RayQueue, rt::PathRay<float>>(13);
}

TEST_CASE("every field of the shadow-ray list survives a push and a read back", "[wavefront][queue]") {
    push_then_read_back<rt::ShadowQueue, rt::ShadowRay<float>>(11);
}

TEST_CASE("copy_ray moves every field of one ray", "[wavefront][queue]") {
    rt::RayQueue a, b;
    a.reserve(8);
    b.reserve(8);
    rt::PathRay<float> r{};
    fill_fields(r, 5);
    rt::store_rays<float>(a, 2, r);
    rt::copy_ray(a, 2, b, 6);
    check_fields(rt::load_ray<float>(b, 6), 5);
    CHECK(b.pixel[6] == 1000 * 5 + 10 * 12 + 7);  // the pixel is the list's last field
}

TEST_CASE("binning sorts a chunk by key and keeps the queue's order within a bin", "[wavefront][bin]") {
    constexpr int count = 300;
    constexpr std::size_t keys = 5;
    std::mt19937 gen(42);
    INFO("seed 42");
    std::vector<std::int32_t> key(count);
    std::vector<int> slots(count);
    for (int i = 0; i < count; ++i) {
        key[std::size_t(i)] = std::int32_t(gen() % keys);
        slots[std::size_t(i)] = i;
    }
    std::vector<int> offsets;
    std::vector<std::int32_t> order(count, -1);
    rt::bin_by_key(key.data(), keys, slots, offsets, order.data());

    // The expected order: a stable sort of the indices by key.
    std::vector<int> expected = slots;
    std::stable_sort(expected.begin(), expected.end(),
                     [&](int a, int b) { return key[std::size_t(a)] < key[std::size_t(b)]; });
    for (int k = 0; k < count; ++k) {
        INFO("position " << k);
        CHECK(order[std::size_t(k)] == expected[std::size_t(k)]);
    }
    // offsets[k] ends bin k.
    REQUIRE(offsets.size() >= keys);
    int end = 0;
    for (std::size_t k = 0; k < keys; ++k) {
        end += int(std::count(key.begin(), key.end(), std::int32_t(k)));
        CHECK(offsets[k] == end);
    }
}

TEST_CASE("binning a chunk of one key leaves it in order", "[wavefront][bin]") {
    constexpr int count = 40;
    const std::vector<std::int32_t> key(count, 2);
    std::vector<int> slots(count);
    for (int i = 0; i < count; ++i) slots[std::size_t(i)] = i;
    std::vector<int> offsets;
    std::vector<std::int32_t> order(count, -1);
    rt::bin_by_key(key.data(), 4, slots, offsets, order.data());
    for (int i = 0; i < count; ++i) CHECK(order[std::size_t(i)] == i);
}

TEST_CASE("primary generation emits every pixel of a tile once per sample and counts progress", "[wavefront][primary]") {
    rt::Scene scene = rt::load_scene_file(RT_SOURCE_DIR "/scenes/showcase.json");
    scene.camera.width = 40;
    scene.camera.height = 30;
    scene.render.samples = 3;
    const rt::SceneData data = rt::make_scene_data(scene, 1);
    rt::FilmTile film;
    film.x0 = 8;
    film.y0 = 4;
    film.width = 7;  // not a multiple of any block width
    film.height = 5;
    std::atomic<std::uint64_t> progress{0};
    film.progress = &progress;
    std::vector<int> seen(std::size_t(film.width * film.height), 0);
    rt::for_each_primary_packet<float>(data, film, [&](const rt::PathRay<float>& r, bool inside) {
        if (!inside) return;
        REQUIRE(r.pixel >= 0);
        REQUIRE(r.pixel < film.width * film.height);
        ++seen[std::size_t(r.pixel)];
        CHECK(r.weight.x == 1.f);
        CHECK(r.medium.x == 0.f);
    });
    for (int n : seen) CHECK(n == scene.render.samples);
    CHECK(progress.load() == std::uint64_t(film.width * film.height * scene.render.samples));
}

TEST_CASE("a wavefront render times each of its stages", "[wavefront][stats]") {
    rt::Scene scene = rt::load_scene_file(RT_SOURCE_DIR "/scenes/showcase.json");
    scene.camera.width = 64;
    scene.camera.height = 36;
    scene.render.samples = 1;
    for (rt::simd::Isa isa : rt::simd::built_isas()) {
        if (!rt::simd::cpu_supports(isa)) continue;
        INFO("isa " << rt::simd::isa_name(isa));
        rt::RenderOptions o;
        o.mode = rt::Mode::wavefront;
        o.isa = isa;
        o.threads = 1;
        const rt::RenderResult r = rt::render(scene, o);
        REQUIRE(!r.counters.bounces.empty());
        const rt::BounceStats& primary = r.counters.bounces[0];
        REQUIRE(primary.rays == 64u * 36u);
        REQUIRE(primary.shadow_rays > 0u);
        CHECK(primary.seconds_intersect > 0);
        if (rt::simd::isa_lanes(isa) > 1) {
            // Edge and mixed-material camera packets are queued, binned and shaded as a stage;
            // partly lit shadow packets are queued and traced as one.
            CHECK(primary.seconds_compact > 0);  // binning and compaction
            CHECK(primary.seconds_shade > 0);
            CHECK(primary.seconds_shadow > 0);
        } else {
            // At width 1 every camera packet is full and of one material: all are shaded in
            // place (timed as intersect), and every shadow packet is all lit (traced from shading).
            // So is every packet of spawned rays: traced at once (showcase's max_depth 5 is below
            // trace_full's 16), so no queue is ever used and no deeper stage is ever timed.
            CHECK(primary.seconds_shade == 0);
            REQUIRE(r.counters.bounces.size() >= 2);
            CHECK(r.counters.bounces[1].rays > 0u);
            for (std::size_t d = 1; d < r.counters.bounces.size(); ++d) {
                INFO("depth " << d);
                const rt::BounceStats& b = r.counters.bounces[d];
                CHECK(b.seconds_intersect == 0);
                CHECK(b.seconds_shade == 0);
                CHECK(b.seconds_shadow == 0);
                CHECK(b.seconds_compact == 0);
            }
        }
        // The packet renderer does not time stages.
        o.mode = rt::Mode::packet;
        const rt::RenderResult p = rt::render(scene, o);
        CHECK(p.counters.bounces[0].seconds_shade == 0);
    }
}
