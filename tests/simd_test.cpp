// simd/: compaction for every mask pattern at every width, the width-1 lane vocabulary, padded aligned storage.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "probes/probes.h"
#include "simd/aligned.h"
#include "simd/compact.h"
#include "simd/lanes.h"
#include "test_util.h"

namespace {

using rt::simd::Isa;
using rt::test::bits;
using rt::test::from_bits;

constexpr std::uint32_t sentinel_bits = 0x7fedbeefu;

/// Lane i of the compaction input: distinct bit patterns, including -0, a denormal, a NaN
/// payload and infinity, so a permutation that moved bits wrongly (or quieted a NaN) shows.
float compact_input(int i) {
    switch (i) {
        case 3: return -0.f;
        case 5: return from_bits(0x00000001u);
        case 7: return from_bits(0x7fc12345u);
        case 11: return std::numeric_limits<float>::infinity();
        default: return float(100 + 3 * i) + 0.25f;
    }
}

/// Checks probe_kernels(isa).compact for every keep mask of its lane count (plus the same masks
/// with garbage above the lane count, which must be ignored); returns the patterns checked.
int check_all_masks(Isa isa) {
    const rt::ProbeKernels& k = rt::probe_kernels(isa);
    const int w = k.lanes;
    REQUIRE(w == rt::simd::isa_lanes(isa));
    alignas(64) float in[16];
    for (int i = 0; i < 16; ++i) in[i] = compact_input(i);
    int bad = 0, checked = 0;
    std::ostringstream first;
    const std::uint32_t patterns = w == 32 ? 0u : (1u << w);
    for (int high = 0; high < 2; ++high) {
        for (std::uint32_t keep = 0; keep < patterns; ++keep) {
            const std::uint32_t arg = high ? keep | ~(patterns - 1u) : keep;
            alignas(64) float out[32];
            for (float& o : out) o = from_bits(sentinel_bits);
            const int n = k.compact(in, arg, out);
            ++checked;
            std::vector<float> expected;
            for (int lane = 0; lane < w; ++lane)
                if ((keep >> lane) & 1u) expected.push_back(in[lane]);
            bool ok = n == int(expected.size());
            for (std::size_t j = 0; ok && j < expected.size(); ++j) ok = bits(out[j]) == bits(expected[j]);
            // compress_store may write a whole packet (lanes floats), never past it.
            for (int j = w; ok && j < 32; ++j) ok = bits(out[j]) == sentinel_bits;
            if (!ok && bad++ < 4) {
                first << rt::simd::isa_name(isa) << " keep 0x" << std::hex << arg << std::dec << ": returned " << n
                      << ", expected " << expected.size() << " lanes; out =";
                for (int j = 0; j < w; ++j) first << ' ' << rt::test::describe(out[j]);
                first << '\n';
            }
        }
    }
    INFO("compact at " << rt::simd::isa_name(isa) << ": " << bad << " of " << checked << " masks wrong\n"
                       << first.str());
    CHECK(bad == 0);
    return checked;
}

}  // namespace

TEST_CASE("compaction keeps order and count for every mask pattern", "[simd]") {
    SECTION("scalar (1 lane)") { CHECK(check_all_masks(Isa::scalar) == 4); }
    for (Isa isa : {Isa::sse42, Isa::avx2, Isa::avx512}) {
        SECTION(rt::simd::isa_name(isa)) {
            if (!rt::simd::cpu_supports(isa)) {
                WARN("skipping " << rt::simd::isa_name(isa) << ": CPU lacks it");
            } else {
                const int lanes = rt::simd::isa_lanes(isa);
                CHECK(check_all_masks(isa) == 2 * (1 << lanes));  // 16, 256, 65536 patterns, twice
            }
        }
    }
}

TEST_CASE("compress_store at width 1 is a branch-free store", "[simd]") {
    float out[2] = {from_bits(sentinel_bits), from_bits(sentinel_bits)};
    // Always stores; advances (returns 1) only when kept.
    CHECK(rt::simd::compress_store<float>(out, 2.5f, false) == 0);
    CHECK(out[0] == 2.5f);
    CHECK(bits(out[1]) == sentinel_bits);
    CHECK(rt::simd::compress_store<float>(out + 1, 3.5f, true) == 1);
    CHECK(out[1] == 3.5f);
    std::int32_t ids[1] = {7};
    CHECK(rt::simd::compress_store<float>(ids, std::int32_t(42), true) == 1);
    CHECK(ids[0] == 42);
}

TEST_CASE("width-1 lane vocabulary: select, any, all, none, bitmask, popcount, first_lanes", "[simd]") {
    namespace s = rt::simd;
    CHECK(s::lanes<float> == 1);
    CHECK(s::is_scalar<float>);
    CHECK(s::select(true, 1.f, 2.f) == 1.f);
    CHECK(s::select(false, 1.f, 2.f) == 2.f);
    CHECK(bits(s::select(true, -0.f, 0.f)) == bits(-0.f));  // a bit-exact choice, not arithmetic
    CHECK(bits(s::select(false, 0.f, from_bits(sentinel_bits))) == sentinel_bits);
    CHECK(s::select(true, std::int32_t(-3), std::int32_t(4)) == -3);
    CHECK(s::select(false, std::uint32_t(3), std::uint32_t(0xffffffffu)) == 0xffffffffu);
    CHECK(s::select(true, false, true) == false);
    CHECK(s::select(false, false, true) == true);
    CHECK(s::any(true));
    CHECK_FALSE(s::any(false));
    CHECK(s::all(true));
    CHECK_FALSE(s::all(false));
    CHECK(s::none(false));
    CHECK_FALSE(s::none(true));
    CHECK(s::bitmask(true) == 1u);
    CHECK(s::bitmask(false) == 0u);
    CHECK(s::popcount(true) == 1);
    CHECK(s::popcount(false) == 0);
    // first_lanes(n): lane 0 is active for any n >= 1, for n <= 0 it is not.
    CHECK(s::first_lanes<float>(1));
    CHECK(s::first_lanes<float>(17));
    CHECK_FALSE(s::first_lanes<float>(0));
    CHECK_FALSE(s::first_lanes<float>(-5));
    CHECK(s::lane(2.5f, 0) == 2.5f);
    CHECK(s::lane(std::int32_t(9), 0) == 9);
    CHECK(s::lane(true, 0));
    int visited = 0, lane_seen = -1;
    s::for_each_lane(true, [&](int l) { ++visited; lane_seen = l; });
    s::for_each_lane(false, [&](int) { ++visited; });
    CHECK(visited == 1);
    CHECK(lane_seen == 0);
}

TEST_CASE("width-1 min, max, abs follow one NaN rule for every width", "[simd]") {
    namespace s = rt::simd;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    CHECK(s::min(1.f, 2.f) == 1.f);
    CHECK(s::min(2.f, 1.f) == 1.f);
    CHECK(s::max(1.f, 2.f) == 2.f);
    CHECK(s::max(2.f, 1.f) == 2.f);
    CHECK(s::min(-3.f, -3.f) == -3.f);
    // a < b ? a : b: with a NaN on either side the comparison is false, so b comes back.
    CHECK(s::min(nan, 1.f) == 1.f);
    CHECK(std::isnan(s::min(1.f, nan)));
    CHECK(s::max(nan, 1.f) == 1.f);
    CHECK(std::isnan(s::max(1.f, nan)));
    // Equal values (+0 and -0 compare equal): b comes back.
    CHECK(bits(s::min(0.f, -0.f)) == bits(-0.f));
    CHECK(bits(s::max(-0.f, 0.f)) == bits(0.f));
    CHECK(s::min(-std::numeric_limits<float>::infinity(), 0.f) == -std::numeric_limits<float>::infinity());
    CHECK(s::abs(-2.5f) == 2.5f);
    CHECK(s::abs(2.5f) == 2.5f);
    CHECK(s::abs(-std::numeric_limits<float>::infinity()) == std::numeric_limits<float>::infinity());
    CHECK(s::abs(-1e-45f) == 1e-45f);
    // x < 0 ? -x : x keeps -0 as -0 (it compares equal to 0); the same at every width.
    CHECK(s::abs(-0.f) == 0.f);
    CHECK(std::isnan(s::abs(nan)));
    CHECK(s::sqrt(4.f) == 2.f);
    CHECK(s::sqrt(2.f) == std::sqrt(2.f));
}

TEST_CASE("width-1 bit casts, conversions, loads, masked stores and gathers", "[simd]") {
    namespace s = rt::simd;
    CHECK(s::as_int(1.f) == 0x3f800000);
    CHECK(bits(s::as_float(std::int32_t(0x40490fdb))) == 0x40490fdbu);
    CHECK(s::as_uint(std::int32_t(-1)) == 0xffffffffu);
    CHECK(s::as_int(std::uint32_t(0x80000000u)) == std::numeric_limits<std::int32_t>::min());
    CHECK(s::to_float(std::int32_t(-7)) == -7.f);
    CHECK(s::to_int(2.9f) == 2);    // truncation toward zero
    CHECK(s::to_int(-2.9f) == -2);
    CHECK(s::int_mask(true));
    CHECK(s::float_mask<float>(false) == false);
    alignas(64) float f[2] = {1.5f, from_bits(sentinel_bits)};
    CHECK(s::load<float>(f) == 1.5f);
    s::store<float>(f + 1, 9.f, false);  // inactive: memory keeps its bits
    CHECK(bits(f[1]) == sentinel_bits);
    s::store<float>(f + 1, 9.f, true);
    CHECK(f[1] == 9.f);
    alignas(64) std::int32_t i[1] = {5};
    s::store<float>(i, std::int32_t(6), false);
    CHECK(i[0] == 5);
    s::store<float>(i, std::int32_t(6), true);
    CHECK(i[0] == 6);
    const float table[] = {10.f, 20.f, 30.f};
    const std::int32_t ids[] = {7, 8, 9};
    CHECK(s::gather<float>(table, std::int32_t(2)) == 30.f);
    CHECK(s::gather<float>(ids, std::int32_t(1)) == 8);
}

TEST_CASE("padded rounds up to the widest packet", "[simd]") {
    using rt::simd::padded;
    CHECK(rt::simd::max_lanes == 16);
    CHECK(padded(0) == 0);
    CHECK(padded(1) == 16);
    CHECK(padded(15) == 16);
    CHECK(padded(16) == 16);
    CHECK(padded(17) == 32);
    CHECK(padded(10011) == 10016);
    static_assert(padded(33) == 48, "padded is constexpr");
    for (std::size_t n = 0; n < 200; ++n) {
        CAPTURE(n);
        CHECK(padded(n) % 16 == 0);
        CHECK(padded(n) >= n);
        CHECK(padded(n) < n + 16);
    }
}

TEST_CASE("AlignedArray is 64-byte aligned, padded with a packet of slack, and zero-initialised", "[simd]") {
    const rt::simd::AlignedArray<float> empty;
    CHECK(empty.data() == nullptr);
    CHECK(empty.capacity() == 0);
    for (std::size_t n : {std::size_t(0), std::size_t(1), std::size_t(15), std::size_t(16), std::size_t(17),
                          std::size_t(1000), std::size_t(100003)}) {
        CAPTURE(n);
        rt::simd::AlignedArray<float> f(n);
        REQUIRE(f.data() != nullptr);
        CHECK(reinterpret_cast<std::uintptr_t>(f.data()) % 64 == 0);
        CHECK(f.capacity() == rt::simd::padded(n) + 16);
        bool all_zero = true;
        for (std::size_t j = 0; j < f.capacity(); ++j) all_zero = all_zero && bits(f[j]) == 0u;  // +0.0f, not -0
        CHECK(all_zero);
        // reset reallocates, aligned and zeroed again, even after the old contents were written.
        for (std::size_t j = 0; j < f.capacity(); ++j) f[j] = 1.f;
        f.reset(n + 5);
        CHECK(reinterpret_cast<std::uintptr_t>(f.data()) % 64 == 0);
        CHECK(f.capacity() == rt::simd::padded(n + 5) + 16);
        all_zero = true;
        for (std::size_t j = 0; j < f.capacity(); ++j) all_zero = all_zero && bits(f[j]) == 0u;
        CHECK(all_zero);

        const rt::simd::AlignedArray<std::int32_t> ints(n);
        CHECK(reinterpret_cast<std::uintptr_t>(ints.data()) % 64 == 0);
        bool ints_zero = true;
        for (std::size_t j = 0; j < ints.capacity(); ++j) ints_zero = ints_zero && ints[j] == 0;
        CHECK(ints_zero);
        const rt::simd::AlignedArray<std::uint32_t> uints(n);
        CHECK(reinterpret_cast<std::uintptr_t>(uints.data()) % 64 == 0);
        CHECK(uints.capacity() == rt::simd::padded(n) + 16);
    }
    // Movable: the buffer travels, the source is left empty.
    rt::simd::AlignedArray<float> a(10);
    a[3] = 4.f;
    float* const p = a.data();
    rt::simd::AlignedArray<float> b(std::move(a));
    CHECK(b.data() == p);
    CHECK(b[3] == 4.f);
    CHECK(a.data() == nullptr);  // a moved-from unique_ptr is null
}
