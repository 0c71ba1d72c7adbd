// BVH build speed work: the built trees must stay exactly the trees of the reference build (hashes of fixed scenes).
#include <catch2/catch.hpp>

#include <cstdint>
#include <cstring>
#include <vector>

#include "bvh/bvh.h"
#include "bvh/wide.h"
#include "core/frame_memory.h"
#include "core/float3.h"
#include "scene/append_triangle.h"
#include "scene/scene.h"

namespace {

/// A 64-bit linear congruential generator (Knuth's MMIX constants): the same numbers on every
/// compiler and library, unlike std:: distributions.
struct Lcg {
    std::uint64_t state;
    std::uint32_t next() {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return std::uint32_t(state >> 32);
    }
    /// Uniform in [lo, hi) from the top 24 bits.
    float uniform(float lo, float hi) { return lo + (hi - lo) * float(next() >> 8) * (1.f / 16777216.f); }
};

/// FNV-1a over raw bytes.
struct Fnv {
    std::uint64_t h = 1469598103934665603ull;
    void add(const void* p, std::size_t n) {
        const auto* b = static_cast<const unsigned char*>(p);
        for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
    }
    template <class T>
    void add(const T& v) {
        add(&v, sizeof v);
    }
};

/// Every field of every node (boxes bit for bit), then the leaf order of the primitives.
std::uint64_t hash_of(const rt::Bvh& bvh) {
    Fnv f;
    for (const rt::BvhNode& n : bvh.nodes) {
        for (int a = 0; a < 3; ++a) {
            f.add(n.lo[a]);
            f.add(n.hi[a]);
        }
        f.add(n.first);
        f.add(n.count);
        f.add(n.axis);
    }
    for (const std::int32_t p : bvh.prims) f.add(p);
    return f.h;
}

/// The wide tree's shape: child boxes bit for bit, inner children's node indices, leaves as -1
/// (their contents are the binary tree's leaf order, hashed above; the group layout depends on
/// the set of primitive kinds, not on the build).
std::uint64_t hash_of(const rt::WideBvh& w) {
    Fnv f;
    for (const rt::WideNode& n : w.nodes) {
        f.add(n.x, sizeof n.x);
        f.add(n.y, sizeof n.y);
        f.add(n.z, sizeof n.z);
        for (const std::int32_t c : n.child) f.add(c >= 0 || c == rt::wide_empty ? c : std::int32_t(-1));
    }
    f.add(std::uint64_t(w.stats.leaves));
    f.add(std::uint64_t(w.stats.depth));
    return f.h;
}

/// 150,000 boxes: most small and scattered, some long and thin, some huge, and runs of
/// coincident copies (equal centroids: the build's median and halving paths).
std::vector<rt::Box3> box_field() {
    Lcg rng{12345};
    std::vector<rt::Box3> boxes;
    const std::size_t n = 150000;
    boxes.reserve(n);
    while (boxes.size() < n) {
        const std::uint32_t kind = rng.next() % 100;
        rt::Box3 b;
        float c[3], e[3];
        for (int a = 0; a < 3; ++a) c[a] = rng.uniform(-100.f, 100.f);
        for (int a = 0; a < 3; ++a) e[a] = rng.uniform(0.f, 0.5f);
        if (kind < 5) e[int(rng.next() % 3)] = rng.uniform(10.f, 80.f);  // long and thin
        if (kind == 5) e[0] = e[1] = e[2] = rng.uniform(50.f, 300.f);  // huge
        for (int a = 0; a < 3; ++a) {
            b.lo[a] = c[a] - e[a];
            b.hi[a] = c[a] + e[a];
        }
        const int copies = kind == 6 ? 40 : 1;
        for (int k = 0; k < copies && boxes.size() < n; ++k) boxes.push_back(b);
    }
    return boxes;
}

/// A jittered 160 x 160 heightfield (51,200 triangles) and 20,000 balls above it.
rt::Scene mixed_scene() {
    Lcg rng{777};
    rt::Scene s;
    const int cells = 160;
    std::vector<rt::Float3> v;
    for (int k = 0; k <= cells; ++k)
        for (int i = 0; i <= cells; ++i)
            v.push_back({-1.f + 2.f * float(i) / cells + rng.uniform(-0.002f, 0.002f), rng.uniform(-0.05f, 0.05f),
                         -1.f + 2.f * float(k) / cells + rng.uniform(-0.002f, 0.002f)});
    const auto at = [&](int i, int k) { return v[std::size_t(k * (cells + 1) + i)]; };
    for (int k = 0; k < cells; ++k)
        for (int i = 0; i < cells; ++i) {
            (void)rt::append_triangle(s.triangles, at(i, k), at(i, k + 1), at(i + 1, k), 0);
            (void)rt::append_triangle(s.triangles, at(i + 1, k), at(i, k + 1), at(i + 1, k + 1), 0);
        }
    for (int j = 0; j < 20000; ++j) {
        const float x = rng.uniform(-1.f, 1.f), y = rng.uniform(0.f, 0.5f), z = rng.uniform(-1.f, 1.f);
        s.spheres.add(x, y, z, rng.uniform(0.002f, 0.02f), 0);
    }
    return s;
}

// The reference hashes were computed with the build of main at commit 6572317 (before the
// build speed work); a faster build must give the same trees, bit for bit. Since session 9 the
// two-thread build lays its nodes out in the one-thread order too (depth first, the subtrees
// built on the two threads appended in that order), so one hash holds for 1 and 2 threads;
// until then the left subtree of the root was appended after the right one, and the two-thread
// arrays hashed to 0x90f4bc080afa5781 (box field) and 0xe182161e5fabc06a (mixed scene).
/// `boxes` as the build reads them: copies of the range asked for (the vector must outlive it).
rt::BoxSource source_of(const std::vector<rt::Box3>& boxes) {
    return [&boxes](std::size_t begin, std::size_t end, rt::Box3* out) {
        std::memcpy(out, boxes.data() + begin, (end - begin) * sizeof(rt::Box3));
    };
}

constexpr std::uint64_t box_field_hash = 0x689c561a4ad82e9dull;
constexpr std::uint64_t mixed_binary_hash = 0x0336f319dd657f36ull;
constexpr std::uint64_t mixed_wide_hash = 0x7b3e19f40ce4e5fdull;

}  // namespace

TEST_CASE("BVH build over a fixed box field gives the reference tree on 1, 2 and 4 threads", "[bvh][bvh_build]") {
    const std::vector<rt::Box3> boxes = box_field();
    const rt::BoxSource source = source_of(boxes);
    for (const int threads : {1, 2, 4}) {  // 4: each of the two threads passes 2 on
        const rt::Bvh bvh = rt::build_bvh(boxes.size(), source, threads);
        INFO("threads " << threads << ", nodes " << bvh.nodes.size() << ", hash " << hash_of(bvh));
        CHECK(bvh.prims.size() == boxes.size());
        CHECK(hash_of(bvh) == box_field_hash);
    }
}

TEST_CASE("BVH build and collapse of a fixed mixed scene give the reference trees", "[bvh][bvh_build]") {
    const rt::Scene s = mixed_scene();
    REQUIRE(s.triangles.size() == 51200);
    for (const int threads : {1, 2}) {
        const rt::Bvh bvh = rt::build_bvh(s.primitives(), threads);
        const rt::WideBvh wide = rt::collapse_bvh(bvh, s.primitives(), threads);
        INFO("threads " << threads << ", binary hash " << hash_of(bvh) << ", wide hash " << hash_of(wide));
        CHECK(hash_of(bvh) == mixed_binary_hash);
        CHECK(hash_of(wide) == mixed_wide_hash);
    }
}

TEST_CASE("BVH collapse of a tree over 65536 binary nodes is the same on 1 and 2 threads", "[bvh][bvh_build]") {
    // Two threads count the kinds below the root's children's two node blocks at once (wide.cpp)
    // and partition the root on both threads (build.cpp); both must give the one-thread trees.
    rt::Scene s = mixed_scene();
    Lcg rng{4242};
    for (int j = 0; j < 60000; ++j) {
        const float x = rng.uniform(-1.f, 1.f), y = rng.uniform(-0.5f, 0.f), z = rng.uniform(-1.f, 1.f);
        s.spheres.add(x, y, z, rng.uniform(0.001f, 0.01f), 0);
    }
    const rt::Bvh one = rt::build_bvh(s.primitives(), 1);
    const rt::Bvh two = rt::build_bvh(s.primitives(), 2);
    REQUIRE(one.nodes.size() > 65536);
    CHECK(two.nodes.size() == one.nodes.size());
    CHECK(two.prims == one.prims);
    CHECK(hash_of(two) == hash_of(one));
    // The same nodes in the same order, so the same SAH sum.
    CHECK(two.stats.sah_cost == one.stats.sah_cost);
    const std::uint64_t wide_one = hash_of(rt::collapse_bvh(one, s.primitives(), 1));
    CHECK(hash_of(rt::collapse_bvh(one, s.primitives(), 2)) == wide_one);
    CHECK(hash_of(rt::collapse_bvh(two, s.primitives(), 2)) == wide_one);
}

namespace {

/// Primitives below binary node `k` (its leaves' counts summed).
std::size_t prims_below(const rt::Bvh& bvh, std::size_t k) {
    const rt::BvhNode& n = bvh.nodes[k];
    if (n.count > 0) return std::size_t(n.count);
    return prims_below(bvh, std::size_t(n.first)) + prims_below(bvh, std::size_t(n.first) + 1);
}

/// Whether subtrees `a` of `x` and `b` of `y` have the same nodes (boxes bit for bit, axis, leaf
/// ranges of the same primitives), visited in tree order: the node arrays may differ in order.
bool same_subtree(const rt::Bvh& x, std::size_t a, const rt::Bvh& y, std::size_t b) {
    const rt::BvhNode &p = x.nodes[a], &q = y.nodes[b];
    if (std::memcmp(p.lo, q.lo, sizeof p.lo) != 0 || std::memcmp(p.hi, q.hi, sizeof p.hi) != 0) return false;
    if (p.count != q.count || p.axis != q.axis) return false;
    if (p.count > 0) {
        for (int k = 0; k < p.count; ++k)
            if (x.prims[std::size_t(p.first + k)] != y.prims[std::size_t(q.first + k)]) return false;
        return true;
    }
    return same_subtree(x, std::size_t(p.first), y, std::size_t(q.first)) &&
           same_subtree(x, std::size_t(p.first) + 1, y, std::size_t(q.first) + 1);
}

/// Two clusters of small boxes on the x axis: `big` boxes in x in [0, 1], 50,000 in [3, 4]
/// (`mirrored`: the big cluster at [3, 4]), so the root's split puts the clusters on its two
/// sides, the larger one left or right.
std::vector<rt::Box3> two_clusters(std::size_t big, bool mirrored) {
    Lcg rng{99};
    std::vector<rt::Box3> boxes;
    const std::size_t small = 50000;
    for (std::size_t i = 0; i < big + small; ++i) {
        const bool in_big = i < big;
        const float x0 = (in_big != mirrored) ? 0.f : 3.f;
        const float c[3] = {x0 + rng.uniform(0.f, 1.f), rng.uniform(0.f, 1.f), rng.uniform(0.f, 1.f)};
        rt::Box3 b;
        for (int a = 0; a < 3; ++a) {
            b.lo[a] = c[a] - 0.001f;
            b.hi[a] = c[a] + 0.001f;
        }
        boxes.push_back(b);
    }
    return boxes;
}

}  // namespace

TEST_CASE("BVH build on 2 threads gives the 1-thread nodes whichever side of the root is larger",
          "[bvh][bvh_build]") {
    // build.cpp builds the root's larger side on the other thread: both cases, left larger and
    // right larger, must give the one-thread tree (the same nodes, the left subtree appended).
    for (const bool mirrored : {false, true}) {
        const std::vector<rt::Box3> boxes = two_clusters(100000, mirrored);
        const rt::BoxSource source = source_of(boxes);
        const rt::Bvh one = rt::build_bvh(boxes.size(), source, 1);
        const rt::Bvh two = rt::build_bvh(boxes.size(), source, 2);
        INFO("mirrored " << mirrored);
        REQUIRE(one.nodes[0].count == 0);
        const auto left = std::size_t(one.nodes[0].first);
        // The clusters split at the root: 100,000 on the big cluster's side, 50,000 on the other.
        CHECK(prims_below(one, left) == (mirrored ? 50000u : 100000u));
        CHECK(prims_below(one, left + 1) == (mirrored ? 100000u : 50000u));
        CHECK(two.nodes.size() == one.nodes.size());
        CHECK(two.prims == one.prims);
        CHECK(same_subtree(one, 0, two, 0));
        CHECK(hash_of(two) == hash_of(one));
    }
}

TEST_CASE("BVH build on 2 threads gives the 1-thread node array when a side of the root is a leaf",
          "[bvh][bvh_build]") {
    // A cluster of 80,000 boxes and one box far away on x: the root's split puts the far box
    // alone on one side (a leaf, nothing to build on its thread) and the cluster on the other,
    // whose two children are then the two threads' subtrees. Far on +x the leaf is the root's
    // right child; mirrored (far on -x), its left, and the first subtree built in place is the
    // right side's.
    for (const bool mirrored : {false, true}) {
        std::vector<rt::Box3> boxes = two_clusters(80000, false);
        boxes.resize(80000);  // the big cluster only, x in [0, 1]
        rt::Box3 far;
        for (int a = 0; a < 3; ++a) {
            far.lo[a] = 0.5f - 0.001f;
            far.hi[a] = 0.5f + 0.001f;
        }
        far.lo[0] = (mirrored ? -1000.f : 1000.f) - 0.001f;
        far.hi[0] = (mirrored ? -1000.f : 1000.f) + 0.001f;
        boxes.insert(boxes.begin() + 40000, far);
        const rt::BoxSource source = source_of(boxes);
        const rt::Bvh one = rt::build_bvh(boxes.size(), source, 1);
        const rt::Bvh two = rt::build_bvh(boxes.size(), source, 2);
        INFO("mirrored " << mirrored);
        REQUIRE(one.nodes[0].count == 0);
        const rt::BvhNode& leaf = one.nodes[std::size_t(one.nodes[0].first) + (mirrored ? 0u : 1u)];
        CHECK(leaf.count == 1);
        CHECK(one.prims[std::size_t(leaf.first)] == 40000);
        CHECK(two.prims == one.prims);
        CHECK(hash_of(two) == hash_of(one));
        CHECK(two.stats.depth == one.stats.depth);
    }
}

namespace {

/// Fills the kept frame blocks (core/frame_memory.h) with blocks of `bytes` each, every byte 0xff
/// (NaN in every float, -1 in every integer): all frame_blocks_kept of them, so that any older
/// kept block is evicted and the next large allocations get these. Returns their addresses.
std::vector<void*> poison_kept_blocks(const std::vector<std::size_t>& bytes) {
    REQUIRE(bytes.size() == std::size_t(rt::frame_blocks_kept));
    std::vector<void*> blocks;
    for (const std::size_t b : bytes) {
        void* p = rt::frame_allocate(b);
        std::memset(p, 0xff, b);
        blocks.push_back(p);
    }
    for (std::size_t k = 0; k < blocks.size(); ++k) rt::frame_release(blocks[k], bytes[k]);
    REQUIRE(rt::frame_blocks_held() == rt::frame_blocks_kept);
    return blocks;
}

}  // namespace

TEST_CASE("BVH build and collapse in reused frame memory full of NaN give the reference trees", "[bvh][bvh_build]") {
    // The build's records and node arrays and the collapse's counts come from frame memory
    // (bvh/memory.h): a block kept from an earlier user holds its bytes, and every element must
    // be written before it is read. Box field, 150,000 boxes: the records are 32 bytes each
    // (4.8 MB, a 6 MiB block), the node array reserves 2 n nodes of 32 bytes (9.6 MB, 10 MiB).
    constexpr std::size_t mib = std::size_t(1) << 20;
    const std::vector<rt::Box3> boxes = box_field();
    const rt::BoxSource source = source_of(boxes);
    for (const int threads : {1, 2, 4}) {
        const std::vector<void*> blocks = poison_kept_blocks({6 * mib, 10 * mib, 6 * mib, 10 * mib});
        const rt::Bvh bvh = rt::build_bvh(boxes.size(), source, threads);
        INFO("threads " << threads << ", hash " << hash_of(bvh));
        // The node array took one of the poisoned 10 MiB blocks (the smallest kept that fits).
        CHECK((bvh.nodes.data() == blocks[1] || bvh.nodes.data() == blocks[3]));
        CHECK(hash_of(bvh) == box_field_hash);
    }
    // Mixed scene, 71,200 primitives: records 2.3 MB (a 4 MiB block), nodes 4.6 MB (6 MiB).
    const rt::Scene s = mixed_scene();
    for (const int threads : {1, 2}) {
        (void)poison_kept_blocks({4 * mib, 6 * mib, 4 * mib, 6 * mib});
        const rt::Bvh bvh = rt::build_bvh(s.primitives(), threads);
        (void)poison_kept_blocks({4 * mib, 6 * mib, 4 * mib, 6 * mib});
        const rt::WideBvh wide = rt::collapse_bvh(bvh, s.primitives(), threads);
        INFO("threads " << threads);
        CHECK(hash_of(bvh) == mixed_binary_hash);
        CHECK(hash_of(wide) == mixed_wide_hash);
    }
}
