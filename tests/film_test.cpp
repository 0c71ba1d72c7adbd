// render/film.h: the fixed point of a film deposit, lane-wide at AVX2 and AVX-512 (simd::store_fixed32),
// bit for bit the scalar `to_fixed`, and the per-lane adds where lanes share a pixel.
#include <catch2/catch.hpp>

#include <cstdint>
#include <limits>
#include <vector>

#include "probes/probes.h"
#include "render/film.h"
#include "simd/aligned.h"
#include "test_util.h"

namespace {

using rt::simd::Isa;
using rt::test::from_bits;

constexpr float nan_f = std::numeric_limits<float>::quiet_NaN();
constexpr float inf_f = std::numeric_limits<float>::infinity();
constexpr std::int64_t max64 = std::numeric_limits<std::int64_t>::max();

/// A float and its fixed point worked out by hand: round(c * 2^32) with halves up, 0 for NaN,
/// negatives and -0, c clamped to 2^30 (2^62).
struct Case {
    float c;
    std::int64_t fixed;
};
const std::vector<Case>& hand_cases() {
    static const std::vector<Case> cases = {
        {nan_f, 0},
        {-nan_f, 0},
        {from_bits(0x7fc12345u), 0},  // a NaN with a payload
        {-1.f, 0},
        {-inf_f, 0},
        {-0.f, 0},
        {0.f, 0},
        {from_bits(0x00000001u), 0},  // 2^-149: 2^-117 + 1/2 truncates to 0
        {from_bits(0x007fffffu), 0},  // the largest denormal, about 2^-126
        {from_bits(0x2f000000u), 1},  // 2^-33: exactly 1/2, rounds up to 1
        {from_bits(0x2effffffu), 0},  // just below 2^-33: 1/2 - 2^-25, rounds down
        {from_bits(0x2fc00000u), 2},  // 3 * 2^-33 = 1.5 * 2^-32: a half, up to 2
        {from_bits(0x30200000u), 3},  // 5 * 2^-33: 2.5, up to 3 (round-to-even would give 2)
        {0.5f, 2147483648},           // 2^31
        {1.f, 4294967296},            // 2^32
        {from_bits(0x3f800001u), 4294967808},  // 1 + 2^-23: 2^32 + 2^9
        {3.75f, 16106127360},                  // 3.75 * 2^32
        {1234567.875f, 5302428647817216},      // 1234567.875 * 2^32, integer and fraction parts
        {from_bits(0x4e7fffffu), 4611685743549480960},  // 2^30 - 64: 2^62 - 2^38
        {1073741824.f, 4611686018427387904},            // 2^30: 2^62
        {from_bits(0x4e800001u), 4611686018427387904},  // 2^30 + 128, clamped
        {std::numeric_limits<float>::max(), 4611686018427387904},
        {inf_f, 4611686018427387904},
    };
    return cases;
}

const Isa wide_isas[] = {Isa::sse42, Isa::avx2, Isa::avx512};

/// Padded, aligned columns for the deposit probe.
struct Lanes {
    rt::simd::AlignedArray<std::int32_t> pixel, active;
    rt::simd::AlignedArray<float> r, g, b;
    explicit Lanes(std::size_t n) : pixel(n), active(n), r(n), g(n), b(n) {}
};

void run_deposit(Isa isa, rt::FilmTile& film, Lanes& l, int count) {
    rt::probe_kernels(isa).deposit(film, l.pixel.data(), l.r.data(), l.g.data(), l.b.data(), l.active.data(), count);
}

}  // namespace

TEST_CASE("to_fixed of NaN, negatives, -0, denormals, halves and values at and above 2^30, worked by hand",
          "[film][formula]") {
    for (const Case& k : hand_cases()) {
        INFO("bits " << std::hex << rt::test::bits(k.c));
        CHECK(rt::to_fixed(k.c) == k.fixed);
    }
}

TEST_CASE("a deposit of one lane per pixel gives to_fixed's hand-worked bits at every ISA", "[film][simd]") {
    const auto& cases = hand_cases();
    const int n = int(cases.size());
    Lanes l{std::size_t(n)};
    for (int i = 0; i < n; ++i) {
        l.pixel[i] = i;
        l.active[i] = 1;
        l.r[i] = cases[i].c;
        l.g[i] = cases[(i + 1) % n].c;
        l.b[i] = cases[(i + 2) % n].c;
    }
    for (Isa isa : {Isa::scalar, Isa::sse42, Isa::avx2, Isa::avx512}) {
        if (!rt::simd::cpu_supports(isa)) {
            WARN("skipping " << rt::simd::isa_name(isa) << ": CPU lacks it");
            continue;
        }
        INFO(rt::simd::isa_name(isa));
        rt::FilmTile film;
        film.reset(0, 0, n, 1);
        run_deposit(isa, film, l, n);
        for (int i = 0; i < n; ++i) {
            INFO("lane " << i);
            CHECK(film.sum[3 * i + 0] == cases[i].fixed);
            CHECK(film.sum[3 * i + 1] == cases[(i + 1) % n].fixed);
            CHECK(film.sum[3 * i + 2] == cases[(i + 2) % n].fixed);
        }
    }
}

TEST_CASE("lanes of one packet that share a pixel all add to it, inactive lanes add nothing, sums saturate",
          "[film][simd]") {
    // 16 lanes (one AVX-512 packet, two AVX2, four SSE4.2), three pixels.
    // Pixel 0: lanes 0, 3, 6, 9, 12, 15 with red 1, 0.5, 2^-33, NaN, -1 and (inactive) 1e30.
    //   red = 2^32 + 2^31 + 1 + 0 + 0 = 6442450945.
    // Pixel 1: lanes 1, 4, 7, 10, 13 with green 2^30 each: 5 * 2^62 saturates at INT64_MAX;
    //   the pixel starts at 7 in green, which saturates too.
    // Pixel 2: lanes 2, 5, 8, 11, 14 with blue 3.75 each, lane 8 inactive: 4 * 16106127360 = 64424509440.
    const float red0[] = {1.f, 0.5f, from_bits(0x2f000000u), nan_f, -1.f, 1e30f};
    Lanes l{std::size_t(16)};
    for (int k = 0; k < 16; ++k) {
        const int pixel = k % 3;
        l.pixel[k] = pixel;
        l.active[k] = 1;
        l.r[k] = pixel == 0 ? red0[k / 3] : 0.f;
        l.g[k] = pixel == 1 ? 1073741824.f : 0.f;
        l.b[k] = pixel == 2 ? 3.75f : 0.f;
    }
    l.active[15] = 0;
    l.active[8] = 0;
    REQUIRE(l.r[0] == 1.f);
    REQUIRE(l.g[1] == 1073741824.f);
    for (Isa isa : {Isa::scalar, Isa::sse42, Isa::avx2, Isa::avx512}) {
        if (!rt::simd::cpu_supports(isa)) continue;
        INFO(rt::simd::isa_name(isa));
        rt::FilmTile film;
        film.reset(0, 0, 3, 1);
        film.sum[3 * 1 + 1] = 7;
        run_deposit(isa, film, l, 16);
        CHECK(film.sum[0] == 6442450945);
        CHECK(film.sum[1] == 0);
        CHECK(film.sum[2] == 0);
        CHECK(film.sum[3] == 0);
        CHECK(film.sum[4] == max64);
        CHECK(film.sum[5] == 0);
        CHECK(film.sum[6] == 0);
        CHECK(film.sum[7] == 0);
        CHECK(film.sum[8] == 64424509440);
    }
}

TEST_CASE("store_fixed32 equals the scalar expression on a sweep of floats in 0 to 2^30 at every ISA",
          "[film][simd]") {
    // Every 3727th bit pattern from +0 up to 2^30 (0x4e800000 patterns), and 2^30 itself: 353 372 floats.
    std::vector<float> in;
    for (std::uint32_t b = 0; b < 0x4e800000u; b += 3727) in.push_back(from_bits(b));
    in.push_back(1073741824.f);
    const int n = int(in.size());
    rt::simd::AlignedArray<float> x(in.size());
    for (int i = 0; i < n; ++i) x[i] = in[i];
    std::vector<std::int64_t> expected(in.size());
    for (int i = 0; i < n; ++i) expected[i] = std::int64_t(double(in[i]) * 4294967296.0 + 0.5);
    for (Isa isa : {Isa::scalar, Isa::sse42, Isa::avx2, Isa::avx512}) {
        if (!rt::simd::cpu_supports(isa)) continue;
        INFO(rt::simd::isa_name(isa));
        std::vector<std::int64_t> out(in.size() + 1, -1);
        rt::probe_kernels(isa).fixed32(x.data(), out.data(), n);
        int bad = 0, first = -1;
        for (int i = 0; i < n; ++i)
            if (out[i] != expected[i] && bad++ == 0) first = i;
        INFO("first mismatch at " << first);
        CHECK(bad == 0);
        CHECK(out[std::size_t(n)] == -1);  // nothing past count
    }
}

TEST_CASE("a deposit equals to_fixed on a sweep of all float bit patterns at every ISA", "[film][simd]") {
    // Every 4099th bit pattern of all 2^32 (both signs, NaNs, infinities, denormals): about a million
    // lanes, each its own pixel, some lanes inactive; compared with the scalar to_fixed.
    std::vector<std::uint32_t> patterns;
    for (std::uint64_t b = 0; b <= 0xffffffffull; b += 4099) patterns.push_back(std::uint32_t(b));
    for (std::uint32_t b : {0x7f800000u, 0xff800000u, 0x80000000u, 0x4e800000u, 0x4e800001u, 0x2f000000u})
        patterns.push_back(b);
    const int n = int(patterns.size());
    Lanes l{patterns.size()};
    for (int i = 0; i < n; ++i) {
        l.pixel[i] = i;
        l.active[i] = i % 7 != 3;
        l.r[i] = from_bits(patterns[i]);
        l.g[i] = from_bits(patterns[i] ^ 0x80000000u);             // the other sign
        l.b[i] = from_bits(patterns[std::size_t(n - 1 - i)]);
    }
    for (Isa isa : wide_isas) {
        if (!rt::simd::cpu_supports(isa)) continue;
        INFO(rt::simd::isa_name(isa));
        rt::FilmTile film;
        film.reset(0, 0, n, 1);
        run_deposit(isa, film, l, n);
        int bad = 0, first = -1;
        for (int i = 0; i < n; ++i) {
            const bool on = l.active[i] != 0;
            const bool ok = film.sum[3 * i + 0] == (on ? rt::to_fixed(l.r[i]) : 0) &&
                            film.sum[3 * i + 1] == (on ? rt::to_fixed(l.g[i]) : 0) &&
                            film.sum[3 * i + 2] == (on ? rt::to_fixed(l.b[i]) : 0);
            if (!ok && bad++ == 0) first = i;
        }
        INFO("first mismatch at lane " << first);
        CHECK(bad == 0);
    }
}
