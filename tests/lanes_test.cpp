// Lane equivalence: every probe kernel, sphere_hits, triangle_hits and closest_hits at SSE4.2, AVX2 and AVX-512 are bit-equal to width 1.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <initializer_list>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/vec3.h"
#include "geometry/sphere.h"
#include "geometry/triangle.h"
#include "probes/probes.h"
#include "render/scene_data.h"
#include "scene/scene.h"
#include "simd/aligned.h"
#include "test_util.h"

namespace {

using rt::Probe;
using rt::simd::AlignedArray;
using rt::simd::Isa;
using V = rt::Vec3<float>;

constexpr float inf = std::numeric_limits<float>::infinity();
/// What inactive lanes' outputs hold before a kernel runs, and must still hold after it: a
/// quiet NaN with a payload no kernel computes.
constexpr std::uint32_t sentinel_bits = 0x7fedbeefu;
constexpr std::int32_t sentinel_prim = 0x5eed5eed;

using rt::test::Rng;

template <class T>
[[nodiscard]] std::uint32_t raw(T v) {
    static_assert(sizeof(T) == 4);
    std::uint32_t u;
    std::memcpy(&u, &v, 4);
    return u;
}

std::string show(float f) { return rt::test::describe(f); }
std::string show(std::int32_t i) { return rt::test::describe_int(i); }

/// SoA input columns, built one row (one ray or one argument tuple) at a time.
struct Columns {
    explicit Columns(int n) : cols(std::size_t(n)) {}
    std::vector<std::vector<float>> cols;

    void row(std::initializer_list<float> values) {
        if (values.size() != cols.size()) FAIL("a row of " << values.size() << " values for " << cols.size() << " columns");
        std::size_t k = 0;
        for (float v : values) cols[k++].push_back(v);
    }
    [[nodiscard]] int size() const { return int(cols[0].size()); }
    /// The values of row i, for failure messages.
    [[nodiscard]] std::string describe_row(int i) const {
        std::ostringstream s;
        s << "inputs:";
        for (std::size_t k = 0; k < cols.size(); ++k) s << " [" << k << "] " << show(cols[k][std::size_t(i)]);
        return s.str();
    }
};

/// 64-byte-aligned, padded copies of the columns, as the kernel tables require.
struct AlignedColumns {
    explicit AlignedColumns(const Columns& c) {
        for (const auto& col : c.cols) {
            arrays.emplace_back(col.size());
            std::memcpy(arrays.back().data(), col.data(), col.size() * sizeof(float));
        }
        for (const auto& a : arrays) ptrs.push_back(a.data());
    }
    std::vector<AlignedArray<float>> arrays;
    std::vector<const float*> ptrs;
};

/// Per lane: 1 active, 0 inactive. Packets of 16 are sometimes all off, sometimes all on,
/// otherwise each lane is on with probability 0.8.
AlignedArray<std::int32_t> make_active(Rng& rng, int count) {
    AlignedArray<std::int32_t> active{std::size_t(count)};
    for (int block = 0; block < count; block += 16) {
        const int mode = rng.integer(0, 9);
        for (int i = block; i < block + 16 && i < count; ++i)
            active[std::size_t(i)] = mode == 0 ? 0 : mode <= 2 ? 1 : (rng.chance(0.8) ? 1 : 0);
    }
    return active;
}

/// Collects bad elements of one comparison; keeps the first few descriptions.
struct Mismatches {
    int count = 0;
    std::string text;
    void add(const std::string& s) {
        if (count++ < 6) text += s + "\n";
    }
};

/// Checks one output column of `isa` against the scalar reference, bit for bit, over the whole
/// padded array: active elements below `count` must equal the reference, every other element
/// must still hold `sentinel` (in the reference too: width 1 must not write them either).
template <class T>
void compare_column(const char* kernel, Isa isa, std::uint32_t seed, const std::string& column, const T* ref,
                    const T* got, T sentinel, const std::int32_t* active, int count, std::size_t total,
                    const std::function<std::string(int)>& inputs, Mismatches& bad) {
    const int lanes = rt::simd::isa_lanes(isa);
    for (std::size_t j = 0; j < total; ++j) {
        const int i = int(j);
        const bool live = i < count && active[j] != 0;
        const auto where = [&] {
            std::ostringstream s;
            s << kernel << ", isa " << rt::simd::isa_name(isa) << ", seed " << seed << ", index " << i << " (lane "
              << i % lanes << " of its packet, " << (live ? "active" : i < count ? "inactive" : "past count")
              << "), output " << column << ": ";
            return s.str();
        };
        if (live) {
            if (raw(ref[j]) != raw(got[j]))
                bad.add(where() + "scalar " + show(ref[j]) + " vs " + rt::simd::isa_name(isa) + " " + show(got[j]) +
                        "; " + inputs(i));
        } else {
            if (raw(got[j]) != raw(sentinel))
                bad.add(where() + "written although not active: " + show(got[j]) + "; " + inputs(i));
            if (raw(ref[j]) != raw(sentinel))
                bad.add(where() + "scalar wrote a lane that is not active: " + show(ref[j]) + "; " + inputs(i));
        }
    }
}

// ---- probe kernels ------------------------------------------------------------------------

struct ProbeSpec {
    Probe kernel;
    const char* name;
    int inputs, outputs;
    std::vector<int> per_packet;  ///< input columns the probe reads once per packet (uniform per render)
    std::function<void(Rng&, Columns&)> random_row;
    std::function<void(Columns&)> adversarial_rows;
};

/// Makes the per-packet columns uniform over every 16-aligned block (the widest packet), so
/// every width sees the same value the scalar reference reads per element.
void make_packet_uniform(Columns& c, const std::vector<int>& per_packet) {
    for (int k : per_packet) {
        auto& col = c.cols[std::size_t(k)];
        for (std::size_t i = 0; i < col.size(); ++i) col[i] = col[i / 16 * 16];
    }
}

/// Runs `spec` over the first `count` rows at every width and compares with width 1.
void check_probe(const ProbeSpec& spec, std::uint32_t seed, const Columns& in, const AlignedArray<std::int32_t>& active,
                int count, const std::vector<Isa>& isas) {
    const AlignedColumns ain(in);
    const std::size_t total = rt::simd::padded(std::size_t(in.size()));
    const auto run = [&](Isa isa) {
        std::vector<AlignedArray<float>> out;
        std::vector<float*> ptrs;
        for (int k = 0; k < spec.outputs; ++k) {
            out.emplace_back(std::size_t(in.size()));
            for (std::size_t j = 0; j < out.back().capacity(); ++j) out.back()[j] = rt::test::from_bits(sentinel_bits);
            ptrs.push_back(out.back().data());
        }
        rt::probe_kernels(isa).probe(spec.kernel, ain.ptrs.data(), ptrs.data(), active.data(), count);
        return out;
    };
    const std::vector<AlignedArray<float>> ref = run(Isa::scalar);
    const auto inputs = [&](int i) { return i < in.size() ? in.describe_row(i) : std::string("(padding)"); };
    for (Isa isa : isas) {
        const std::vector<AlignedArray<float>> got = run(isa);
        Mismatches bad;
        for (int k = 0; k < spec.outputs; ++k)
            compare_column(spec.name, isa, seed, std::to_string(k), ref[std::size_t(k)].data(),
                           got[std::size_t(k)].data(), rt::test::from_bits(sentinel_bits), active.data(), count, total,
                           inputs, bad);
        INFO("probe " << spec.name << " at " << rt::simd::isa_name(isa) << ", seed " << seed << ", " << count
                      << " rows: " << bad.count << " bad elements\n"
                      << bad.text);
        CHECK(bad.count == 0);
    }
}

/// Special and extreme arguments of exp: the clamps at -87.3 / 88 / 88.7, infinities, tiny and huge values, ln 2 multiples.
const std::vector<float> exp_specials = {0.f,     -0.f,     1.f,      -1.f,    0.5f,    -0.5f,    87.3f,  -87.3f,
                                         -87.31f, -87.29f,  88.f,     88.0001f, 88.5f,  88.7f,    88.71f, 89.f,
                                         100.f,   -100.f,   inf,      -inf,    1e-30f,  -1e-30f,  1e30f,  -1e30f,
                                         1e-45f,  -1e-45f,  1.17549435e-38f,   0.693147182f, -0.693147182f,
                                         0.346573591f, -0.346573591f, 1.03972077f, 44.3614196f, -44.3614196f};

std::vector<ProbeSpec> probe_specs() {
    std::vector<ProbeSpec> s;
    s.push_back({Probe::exp, "exp", 1, 1, {},
                 [](Rng& r, Columns& c) {
                     const int kind = r.integer(0, 9);
                     c.row({kind < 6 ? r.uniform(-90.f, 90.f) : kind < 9 ? r.uniform(-1.f, 1.f) : r.uniform(-1e-3f, 1e-3f)});
                 },
                 [](Columns& c) {
                     for (float x : exp_specials) c.row({x});
                     c.row({std::numeric_limits<float>::quiet_NaN()});
                     // Around the rounding boundaries of n = floor(x log2 e + 1/2): x = (k + 1/2) ln 2.
                     for (int k = -126; k <= 127; k += 7) {
                         const float x = float((k + 0.5) * 0.6931471805599453);
                         c.row({x});
                         c.row({std::nextafter(x, inf)});
                         c.row({std::nextafter(x, -inf)});
                     }
                 }});
    s.push_back({Probe::pow, "pow", 2, 1, {},
                 [](Rng& r, Columns& c) {
                     const float x = r.chance(0.85) ? r.uniform(0.f, 1.f) : r.uniform(1.f, 2.f);
                     const float p = r.chance(0.5) ? r.uniform(0.5f, 2000.f) : float(r.integer(1, 256));
                     c.row({x, p});
                 },
                 [](Columns& c) {
                     for (float x : {0.f, 1.f, 7.8886091e-31f, 7.8886096e-31f, 7.8886086e-31f, 1e-38f, 1e-45f, 0.5f,
                                     0.99999994f, 1.00000012f, 2.f, 1e10f})
                         for (float p : {1.f, 0.5f, 2.f, 64.f, 1000.f, 1e4f, 1e-3f}) c.row({x, p});
                 }});
    s.push_back({Probe::schlick, "schlick", 2, 1, {},
                 [](Rng& r, Columns& c) { c.row({r.uniform(0.f, 1.f), r.uniform(1.f, 3.f)}); },
                 [](Columns& c) {
                     for (float cs : {0.f, -0.f, 1.f, 1e-30f, 0.99999994f, 0.5f})
                         for (float ior : {1.f, 1.00001f, 1.5f, 2.4f, 1e6f}) c.row({cs, ior});
                 }});
    s.push_back({Probe::beer, "beer", 4, 3, {},
                 [](Rng& r, Columns& c) {
                     const auto a = [&] { return r.chance(0.3) ? 0.f : r.uniform(0.f, 5.f); };
                     const float t = r.chance(0.1) ? inf : r.chance(0.05) ? 0.f : r.uniform(0.f, 50.f);
                     c.row({a(), a(), a(), t});
                 },
                 [](Columns& c) {
                     for (float a : {0.f, 1e-45f, 1e-20f, 0.5f, 1.f, 1e6f})
                         for (float t : {0.f, -0.f, 1e-30f, 2.f, 1e30f, inf}) c.row({a, 0.f, a * 2.f, t});
                 }});
    s.push_back({Probe::reflect, "reflect", 6, 3, {},
                 [](Rng& r, Columns& c) {
                     const V d = r.unit(), n = r.unit();
                     c.row({d.x, d.y, d.z, n.x, n.y, n.z});
                 },
                 [](Columns& c) {
                     const V dirs[] = {V(1, 0, 0), V(-0.f, 1, 0), V(0, 0, -1), V(0.6f, -0.8f, 0), V(-0.f, -0.f, -1)};
                     for (const V& d : dirs)
                         for (const V& n : dirs) c.row({d.x, d.y, d.z, n.x, n.y, n.z});
                     c.row({1e20f, -1e20f, 0.f, 0.f, 1.f, 0.f});
                     c.row({1e-30f, 1.f, -1e-30f, 1.f, 0.f, 0.f});
                 }});
    s.push_back({Probe::refract, "refract", 7, 4, {},
                 [](Rng& r, Columns& c) {
                     const V d = r.unit();
                     V n = r.unit();
                     if (rt::dot(d, n) > 0.f) n = -n;  // n faces the incoming ray
                     const float ior = r.uniform(1.f, 2.5f);
                     const int kind = r.integer(0, 2);
                     const float eta = kind == 0 ? 1.f / ior : kind == 1 ? ior : r.uniform(0.2f, 5.f);
                     c.row({d.x, d.y, d.z, n.x, n.y, n.z, eta});
                 },
                 [](Columns& c) {
                     // Normal incidence, grazing, exactly critical (k = 0 for eta 2), just either side.
                     c.row({0.f, -1.f, 0.f, 0.f, 1.f, 0.f, 1.f / 1.5f});
                     c.row({0.f, -1.f, -0.f, -0.f, 1.f, 0.f, 1.5f});
                     c.row({1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 1.5f});
                     c.row({1.f, -0.f, 0.f, 0.f, 1.f, 0.f, 1.f / 1.5f});
                     c.row({0.5f, -0.8660254f, 0.f, 0.f, 1.f, 0.f, 2.f});
                     c.row({0.5f, -0.8660254f, 0.f, 0.f, 1.f, 0.f, 2.0000002f});
                     c.row({0.5f, -0.8660254f, 0.f, 0.f, 1.f, 0.f, 1.9999999f});
                     c.row({0.70710677f, -0.70710677f, 0.f, 0.f, 1.f, 0.f, 1.4142135f});
                     for (float eta : {1.f, 1e-3f, 100.f})
                         c.row({0.6f, -0.8f, 0.f, 0.f, 1.f, 0.f, eta});
                 }});
    s.push_back({Probe::blinn_phong, "blinn_phong", 13, 3, {},
                 [](Rng& r, Columns& c) {
                     const V n = r.unit(), l = r.unit(), d = r.unit();
                     c.row({n.x, n.y, n.z, l.x, l.y, l.z, d.x, d.y, d.z, r.uniform(0.f, 1.f), r.uniform(0.f, 1.f),
                            r.chance(0.2) ? float(r.integer(1, 8)) : r.uniform(1.f, 1000.f), r.uniform(0.f, 5.f)});
                 },
                 [](Columns& c) {
                     // l = d makes l - d = 0 (h is 0/0); l = -d (v = l) gives h = l; n.l = 0 exactly.
                     c.row({0, 0, 1, 0, 0, -1, 0, 0, -1, 0.5f, 0.5f, 10.f, 1.f});
                     c.row({0, 0, 1, 0, 0, 1, 0, 0, -1, 0.5f, 0.5f, 10.f, 1.f});
                     c.row({0, 0, 1, 1, 0, 0, 0, 0, -1, 0.5f, 0.5f, 10.f, 1.f});
                     c.row({0, 0, 1, -0.f, -0.f, 1, -0.f, -0.f, -1, 1.f, 1.f, 1e4f, 1e6f});
                     c.row({0, 0, 1, 0.70710677f, 0, 0.70710677f, 0.70710677f, 0, -0.70710677f, 0.2f, 0.5f, 100.f, 1.f});
                     c.row({0, 1, 0, 0, 1, 0, 0, 1, 0, 0.f, 0.f, 1.f, 0.f});
                 }});
    s.push_back({Probe::hash, "hash", 4, 1, {0, 3},
                 [](Rng& r, Columns& c) {
                     const auto big = [&] { return float(r.integer(0, (1 << 24) - 1)); };
                     c.row({big(), big(), r.chance(0.5) ? float(r.integer(0, 64)) : big(), float(r.integer(0, 8))});
                 },
                 [](Columns& c) {
                     for (float seed : {0.f, 16777215.f})
                         for (int k = 0; k < 16; ++k)
                             c.row({seed, k % 2 ? 16777215.f : float(k), k % 3 ? 0.f : 16777215.f, k < 8 ? 0.f : 1.f});
                 }});
    s.push_back({Probe::camera_ray, "camera_ray", 2, 6, {},
                 [](Rng& r, Columns& c) { c.row({r.uniform(0.f, 64.f), r.uniform(0.f, 48.f)}); },
                 [](Columns& c) {
                     for (float px : {0.f, -0.f, 0.5f, 32.f, 63.5f, 64.f, 1e6f, -1e6f})
                         for (float py : {0.f, 24.f, 48.f, 47.99999f}) c.row({px, py});
                 }});
    s.push_back({Probe::sample_offset, "sample_offset", 5, 2, {2, 3, 4},
                 [](Rng& r, Columns& c) {
                     // kind, strata, seed are made uniform per packet afterwards.
                     const int kind = r.integer(0, 2), strata = r.integer(1, 8);
                     const float sample = r.chance(0.8) ? float(r.integer(0, strata * strata - 1))
                                                        : float(r.integer(0, (1 << 22) - 1));
                     c.row({float(r.integer(0, (1 << 24) - 1)), sample, float(kind), float(strata),
                            float(r.integer(0, 1000))});
                 },
                 [](Columns& c) {
                     for (int kind = 0; kind <= 2; ++kind)
                         for (int strata : {1, 4})
                             for (int k = 0; k < 16; ++k)
                                 c.row({k % 2 ? 16777215.f : float(k), float(k % (strata * strata)), float(kind),
                                        float(strata), 0.f});
                     // seed 0, pixel 6673560: r0 = 1 - 2^-24 (the top of [0,1)); its own packet.
                     for (int k = 0; k < 16; ++k) c.row({6673560.f, float(k % 9), 1.f, 3.f, 0.f});
                 }});
    const auto occluder_rays = [](Rng& r, Columns& c, bool sphere) {
        const V org = r.in_box(4.f);
        // Aim near the unit sphere, or near the unit triangle (0,0,0) (1,0,0) (0,1,0).
        V target = r.in_box(1.3f);
        if (!sphere) {
            const float x = r.uniform(-0.2f, 1.2f), y = r.uniform(-0.2f, 1.2f);
            target = V(x, y, r.chance(0.2) ? r.uniform(-0.1f, 0.1f) : 0.f);
        }
        const V to = target - org;
        if (rt::dot(to, to) < 1e-8f) return;
        const V d = rt::normalize(to);
        const float t_max = r.chance(0.3) ? inf : r.uniform(0.f, 10.f);
        c.row({org.x, org.y, org.z, d.x, d.y, d.z, t_max});
    };
    s.push_back({Probe::sphere_occludes, "sphere_occludes", 7, 1, {},
                 [occluder_rays](Rng& r, Columns& c) { occluder_rays(r, c, true); },
                 [](Columns& c) {
                     // From the surface outwards and inwards, tangent, through the centre, t_max at the hit.
                     c.row({1, 0, 0, 1, 0, 0, inf});
                     c.row({1, 0, 0, -1, 0, 0, inf});
                     c.row({1, 0, 0, 0, 1, 0, inf});
                     c.row({1, -5, 0, 0, 1, 0, inf});
                     c.row({1.0000001f, -5, 0, 0, 1, 0, inf});
                     c.row({0, 0, -5, -0.f, -0.f, 1, 4.f});
                     c.row({0, 0, -5, 0, 0, 1, 4.0000005f});
                     c.row({0, 0, -5, 0, 0, 1, 0.f});
                     c.row({0, 0, 0, 0, 0, 1, inf});
                     c.row({0, 0, 1e6f, 0, 0, -1, inf});
                     c.row({0, 0, 1e6f, 0, 0, -1, 999999.f});
                 }});
    s.push_back({Probe::triangle_occludes, "triangle_occludes", 7, 1, {},
                 [occluder_rays](Rng& r, Columns& c) { occluder_rays(r, c, false); },
                 [](Columns& c) {
                     // Vertices, edges, parallel in and above the plane, from the plane, t_max at the hit.
                     for (const V& p : {V(0, 0, 0), V(1, 0, 0), V(0, 1, 0), V(0.5f, 0, 0), V(0, 0.5f, 0), V(0.5f, 0.5f, 0)})
                         c.row({p.x, p.y, 1.f, 0.f, -0.f, -1.f, inf});
                     c.row({-1, 0.25f, 0, 1, 0, 0, inf});
                     c.row({-1, 0.25f, 1, 1, 0, 0, inf});
                     c.row({0.25f, 0.25f, 0, 0, 0, 1, inf});
                     c.row({0.25f, 0.25f, 0, 0, 0, -1, inf});
                     c.row({0.25f, 0.25f, 1, 0, 0, -1, 1.f});
                     c.row({0.25f, 0.25f, 1, 0, 0, -1, 1.0000001f});
                     c.row({0.25f, 0.25f, 1e6f, 0, 0, -1, inf});
                 }});
    s.push_back({Probe::zero_or_nan, "zero_or_nan", 1, 1, {},
                 [](Rng& r, Columns& c) {
                     const float pick[] = {0.f, -0.f, std::numeric_limits<float>::quiet_NaN(), 1e-45f, -1e-45f, inf, -inf};
                     c.row({r.chance(0.3) ? pick[r.integer(0, 6)] : r.uniform(-2.f, 2.f)});
                 },
                 [](Columns& c) {
                     for (float x : {0.f, -0.f, std::numeric_limits<float>::quiet_NaN(), -std::numeric_limits<float>::quiet_NaN(),
                                     1e-45f, -1e-45f, std::numeric_limits<float>::min(), 1.f, -1.f, inf, -inf})
                         c.row({x});
                 }});
    return s;
}

/// Rows for one probe: 10,000 random, the adversarial ones, then random ones up to a count that
/// is 11 mod 16, so the last packet is partial at every width (11 = 3 mod 4 and mod 8).
Columns build_rows(const ProbeSpec& spec, Rng& rng) {
    Columns c(spec.inputs);
    while (c.size() < 10000) spec.random_row(rng, c);
    spec.adversarial_rows(c);
    while (c.size() % 16 != 11) spec.random_row(rng, c);
    make_packet_uniform(c, spec.per_packet);
    return c;
}

}  // namespace

TEST_CASE("probe kernels are bit-equal at every width", "[lanes]") {
    const std::vector<Isa> isas = rt::test::runnable_simd_isas();
    std::uint32_t seed = 20240601u;
    for (const ProbeSpec& spec : probe_specs()) {
        ++seed;
        SECTION(spec.name) {
            Rng rng(seed);
            const Columns rows = build_rows(spec, rng);
            const AlignedArray<std::int32_t> active = make_active(rng, rows.size());
            check_probe(spec, seed, rows, active, rows.size(), isas);
            // SIMD: short runs, every count up to two AVX-512 packets, so the partial masks of every
            // width are exercised with all lanes active and the rest of the array untouched.
            AlignedArray<std::int32_t> all(std::size_t(rows.size()));
            for (std::size_t i = 0; i < std::size_t(rows.size()); ++i) all[i] = 1;
            for (int count = 0; count <= 33; ++count) check_probe(spec, seed, rows, all, count, isas);
        }
    }
}

// ---- sphere_hits and triangle_hits ------------------------------------------------------------

namespace {

/// Rays (6 columns) with their incoming hits, as ProbeRays / ProbeHits take them.
struct RaySet {
    Columns rays{6};
    std::vector<float> t;
    std::vector<std::int32_t> prim;

    void add(const V& org, const V& dir, float t0 = inf, std::int32_t prim0 = rt::no_hit) {
        rays.row({org.x, org.y, org.z, dir.x, dir.y, dir.z});
        t.push_back(t0);
        prim.push_back(prim0);
    }
    /// Aims from `org` at `target`; skips degenerate directions.
    void aim(const V& org, const V& target) {
        const V to = target - org;
        if (!(rt::dot(to, to) > 0.f) || !std::isfinite(rt::dot(to, to))) return;
        add(org, rt::normalize(to));
    }
    [[nodiscard]] int size() const { return rays.size(); }
};

/// Gives the incoming hits of `set` their variety: most lanes start with no hit (t = inf), some
/// with an earlier finite hit, some with a hit at exactly the distance the kernel will find
/// (`exact_t`, from the width-1 body) held by ids -1..2, so the lower-id tie rule decides (and
/// with -1, no_hit, the open interval (t_min, t_max) rejects it); inactive lanes hold the sentinels.
void vary_hits(Rng& rng, RaySet& set, const std::function<float(int)>& exact_t, float scale,
               const AlignedArray<std::int32_t>& active) {
    for (int i = 0; i < set.size(); ++i) {
        const std::size_t j = std::size_t(i);
        if (active[j] == 0) {
            set.t[j] = rt::test::from_bits(sentinel_bits);
            set.prim[j] = sentinel_prim;
            continue;
        }
        const int kind = rng.integer(0, 9);
        if (kind == 0) {
            set.t[j] = rng.uniform(0.f, 10.f * scale);
            set.prim[j] = rng.integer(-1, 3);
        } else if (kind <= 2) {
            const float t = exact_t(i);
            if (std::isfinite(t)) {
                set.t[j] = t;
                set.prim[j] = rng.integer(-1, 2);
            }
        }
    }
}

/// Runs `hits_of(kernels, rays, active, hits)` at every width on copies of the incoming hits
/// and compares t and prim bit for bit with width 1: over the whole set, then over its first
/// 0..33 rays (every partial packet of every width, with the rest of the arrays untouched).
void check_hits(const char* kernel, std::uint32_t seed, const RaySet& set, const AlignedArray<std::int32_t>& active,
                const std::vector<Isa>& isas,
                const std::function<void(const rt::ProbeKernels&, const rt::ProbeRays&, const std::int32_t*, rt::ProbeHits)>&
                    hits_of,
                const std::function<void(const float*, const std::int32_t*)>& check_reference = {}) {
    const AlignedColumns cols(set.rays);
    const std::size_t total = rt::simd::padded(std::size_t(set.size()));
    struct Out {
        AlignedArray<float> t;
        AlignedArray<std::int32_t> prim;
    };
    std::vector<int> counts = {set.size()};
    for (int n = 0; n <= 33; ++n) counts.push_back(n);
    for (const int count : counts) {
        const rt::ProbeRays rays{cols.ptrs[0], cols.ptrs[1], cols.ptrs[2], cols.ptrs[3], cols.ptrs[4], cols.ptrs[5],
                                 count};
        const auto run = [&](Isa isa) {
            Out out{AlignedArray<float>(std::size_t(set.size())), AlignedArray<std::int32_t>(std::size_t(set.size()))};
            for (std::size_t j = 0; j < out.t.capacity(); ++j) {
                const bool in_range = j < std::size_t(count);
                out.t[j] = in_range ? set.t[j] : rt::test::from_bits(sentinel_bits);
                out.prim[j] = in_range ? set.prim[j] : sentinel_prim;
            }
            hits_of(rt::probe_kernels(isa), rays, active.data(), rt::ProbeHits{out.t.data(), out.prim.data()});
            return out;
        };
        const Out ref = run(Isa::scalar);
        if (check_reference && count == set.size()) check_reference(ref.t.data(), ref.prim.data());
        const auto inputs = [&](int i) {
            if (i >= set.size()) return std::string("(padding)");
            return set.rays.describe_row(i) + " hit in: t " + show(set.t[std::size_t(i)]) + " prim " +
                   show(set.prim[std::size_t(i)]);
        };
        for (Isa isa : isas) {
            const Out got = run(isa);
            Mismatches bad;
            compare_column(kernel, isa, seed, "t", ref.t.data(), got.t.data(), rt::test::from_bits(sentinel_bits),
                           active.data(), count, total, inputs, bad);
            compare_column(kernel, isa, seed, "prim", ref.prim.data(), got.prim.data(), sentinel_prim, active.data(),
                           count, total, inputs, bad);
            INFO(kernel << " at " << rt::simd::isa_name(isa) << ", seed " << seed << ", " << count << " rays: "
                        << bad.count << " bad elements\n"
                        << bad.text);
            CHECK(bad.count == 0);
        }
    }
}

/// Pads `set` with random rays from `more` until its size is 11 mod 16 (a partial last packet).
void pad_partial(RaySet& set, const std::function<void()>& more) {
    while (set.size() % 16 != 11) more();
}

using HitsKernel = std::function<void(const rt::ProbeKernels&, const rt::ProbeRays&, const std::int32_t*, rt::ProbeHits)>;

/// At every width, width 1 included: `whole_scene` (closest_hits through the BVH of a
/// one-primitive scene) must return exactly what `one_primitive` (sphere_hits or triangle_hits)
/// returns for the same rays and incoming hits. The BVH may cull, never change an answer.
void check_same_answers(const char* what, std::uint32_t seed, const RaySet& set,
                        const AlignedArray<std::int32_t>& active, const std::vector<Isa>& isas,
                        const HitsKernel& one_primitive, const HitsKernel& whole_scene) {
    const AlignedColumns cols(set.rays);
    const int count = set.size();
    const std::size_t total = rt::simd::padded(std::size_t(count));
    const rt::ProbeRays rays{cols.ptrs[0], cols.ptrs[1], cols.ptrs[2], cols.ptrs[3], cols.ptrs[4], cols.ptrs[5], count};
    const auto run = [&](Isa isa, const HitsKernel& kernel, AlignedArray<float>& t, AlignedArray<std::int32_t>& prim) {
        t.reset(std::size_t(count));
        prim.reset(std::size_t(count));
        for (std::size_t j = 0; j < t.capacity(); ++j) {
            t[j] = j < set.t.size() ? set.t[j] : rt::test::from_bits(sentinel_bits);
            prim[j] = j < set.prim.size() ? set.prim[j] : sentinel_prim;
        }
        kernel(rt::probe_kernels(isa), rays, active.data(), rt::ProbeHits{t.data(), prim.data()});
    };
    const auto inputs = [&](int i) {
        if (i >= count) return std::string("(padding)");
        return set.rays.describe_row(i) + " hit in: t " + show(set.t[std::size_t(i)]) + " prim " +
               show(set.prim[std::size_t(i)]);
    };
    std::vector<Isa> all = {Isa::scalar};
    all.insert(all.end(), isas.begin(), isas.end());
    for (Isa isa : all) {
        AlignedArray<float> t1, t2;
        AlignedArray<std::int32_t> p1, p2;
        run(isa, one_primitive, t1, p1);
        run(isa, whole_scene, t2, p2);
        Mismatches bad;
        // "scalar" in the messages below is the one-primitive kernel, the other value closest_hits.
        compare_column(what, isa, seed, "t", t1.data(), t2.data(), rt::test::from_bits(sentinel_bits), active.data(),
                       count, total, inputs, bad);
        compare_column(what, isa, seed, "prim", p1.data(), p2.data(), sentinel_prim, active.data(), count, total, inputs,
                       bad);
        INFO(what << " at " << rt::simd::isa_name(isa) << ", seed " << seed << ", " << count << " rays: " << bad.count
                  << " answers differ (first value: one-primitive kernel, second: closest_hits)\n"
                  << bad.text);
        CHECK(bad.count == 0);
    }
}

/// A scene holding exactly the given primitives, one grey material, a camera (unused).
rt::Scene scene_of(const std::vector<rt::SphereData>& spheres, const std::vector<rt::TriangleData>& triangles) {
    rt::Scene scene;
    scene.path = "<lanes_test>";
    scene.camera = rt::CameraSpec{{0, 0, 10}, {0, 0, 0}, {0, 1, 0}, 45.f, 16, 16};
    scene.materials.push_back(rt::Material{});
    for (const rt::SphereData& sp : spheres) {
        scene.spheres.add(sp.center.x, sp.center.y, sp.center.z, sp.radius, 0);
    }
    rt::Triangles& tr = scene.triangles;
    for (const rt::TriangleData& t : triangles) {
        tr.ax.push_back(t.a.x); tr.ay.push_back(t.a.y); tr.az.push_back(t.a.z);
        tr.bx.push_back(t.b.x); tr.by.push_back(t.b.y); tr.bz.push_back(t.b.z);
        tr.cx.push_back(t.c.x); tr.cy.push_back(t.c.y); tr.cz.push_back(t.c.z);
        const V n = rt::cross(V(t.b) - V(t.a), V(t.c) - V(t.a));
        const V u = rt::dot(n, n) > 0.f ? rt::normalize(n) : V(0, 0, 1);
        tr.nx.push_back(u.x); tr.ny.push_back(u.y); tr.nz.push_back(u.z);
        tr.material.push_back(0);
    }
    return scene;
}

}  // namespace

TEST_CASE("sphere_hits is bit-equal at every width", "[lanes]") {
    const std::vector<Isa> isas = rt::test::runnable_simd_isas();
    const rt::SphereData spheres[] = {
        {{0, 0, 0}, 1.f}, {{1.5f, -2.f, 3.f}, 0.75f}, {{-3.f, 4.f, -5.f}, 2.5f},
        {{1e4f, -1e4f, 3e3f}, 1e-2f},  // small and far from the origin
        {{0, 0, 0}, 1e5f},             // huge
        {{0.1f, 0.2f, 0.3f}, 1e-3f},   // tiny
    };
    int total_rays = 0;
    std::uint32_t seed = 777000u;
    for (const rt::SphereData& s : spheres) {
        ++seed;
        CAPTURE(seed, s.center.x, s.center.y, s.center.z, s.radius);
        Rng rng(seed);
        const V c(s.center);
        const float r = s.radius;
        RaySet set;
        const auto random_ray = [&] {
            const V u = rng.unit();
            const V org = c + u * (r * rng.uniform(0.f, 8.f));
            if (rng.chance(0.1)) {
                set.add(org, rng.unit());
            } else {
                const V w = rng.unit();
                set.aim(org, c + w * (r * rng.uniform(0.f, 1.3f)));
            }
        };
        for (int i = 0; i < 2000; ++i) random_ray();
        // Adversarial: axis-aligned rays (zero and negative-zero components) passing at 0, r/2,
        // just inside r, exactly r (tangent) and just outside; rays starting exactly on the
        // surface going in, out and along it; from the centre; from very far away.
        const V axes[] = {V(1, 0, 0), V(-1, -0.f, 0), V(0, 1, -0.f), V(-0.f, -1, 0), V(0, 0, 1), V(0, -0.f, -1)};
        for (const V& a : axes) {
            const V perp = std::fabs(a.x) > 0.f ? V(0, 1, 0) : V(1, 0, 0);
            for (float off : {0.f, 0.5f, 0.99999f, 1.f, 1.00001f}) set.add(c - a * (3.f * r) + perp * (off * r), a);
            set.add(c + a * r, a);
            set.add(c + a * r, -a);
            set.add(c + a * r, perp);
            set.add(c, a);
        }
        for (int i = 0; i < 60; ++i) {
            const V u = rng.unit();
            const V p = c + u * r;  // on the surface, to float rounding
            set.add(p, rng.unit());
            set.add(p, -u);
            set.add(p, u);
            set.add(p, rt::normalize(rt::cross(u, rng.unit())));
            const V far = c + rng.unit() * (r * 1e6f);
            const V w = rng.unit();
            set.aim(far, c + w * (r * rng.uniform(0.f, 1.1f)));
        }
        pad_partial(set, random_ray);
        const AlignedArray<std::int32_t> active = make_active(rng, set.size());
        vary_hits(rng, set,
                  [&](int i) {
                      const auto& k = set.rays.cols;
                      const std::size_t j = std::size_t(i);
                      rt::Ray<float> ray;
                      ray.org = V(k[0][j], k[1][j], k[2][j]);
                      ray.dir = V(k[3][j], k[4][j], k[5][j]);
                      rt::Hit<float> h;
                      return rt::intersect<float>(s, 0, ray, h, true) ? h.t : inf;
                  },
                  r, active);
        total_rays += set.size();
        const HitsKernel one = [&](const rt::ProbeKernels& k, const rt::ProbeRays& rays, const std::int32_t* act,
                                   rt::ProbeHits hits) { k.sphere_hits(s.center, s.radius, rays, act, hits); };
        check_hits("sphere_hits", seed, set, active, isas, one);
        const rt::Scene scene = scene_of({s}, {});
        const rt::SceneData data = rt::make_scene_data(scene);
        check_same_answers("closest_hits vs sphere_hits", seed, set, active, isas, one,
                           [&](const rt::ProbeKernels& k, const rt::ProbeRays& rays, const std::int32_t* act,
                               rt::ProbeHits hits) { k.closest_hits(data, rays, act, hits); });
    }
    CHECK(total_rays >= 10000);
}

TEST_CASE("triangle_hits is bit-equal at every width", "[lanes]") {
    const std::vector<Isa> isas = rt::test::runnable_simd_isas();
    const rt::TriangleData triangles[] = {
        {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}},
        {{1, 2, 3}, {-2, 0.5f, 4}, {0, -3, -1}},
        {{2, -1, -1}, {2, 1, -1}, {2, 0, 1}},                         // in the plane x = 2
        {{1e4f, 1e4f, -1e4f}, {1e4f + 5, 1e4f, -1e4f}, {1e4f, 1e4f + 5, -1e4f + 1}},  // far away
        {{0.1f, 0.1f, 0.1f}, {0.101f, 0.1f, 0.1f}, {0.1f, 0.101f, 0.1f}},             // tiny
        {{-1, 0, 0}, {1, 0, 0}, {0, 1e-4f, 0}},                                       // a sliver
        {{0, 0, 0}, {0, 0, 0}, {0, 1, 0}},                                            // degenerate: M = 0
    };
    int total_rays = 0;
    std::uint32_t seed = 888000u;
    for (const rt::TriangleData& tri : triangles) {
        ++seed;
        CAPTURE(seed);
        Rng rng(seed);
        const V a(tri.a), b(tri.b), c(tri.c);
        const V centre = (a + b + c) / 3.f;
        const float size = std::max(rt::length(b - a), std::max(rt::length(c - a), 1e-3f));
        const auto point = [&](float beta, float gamma) { return a + (b - a) * beta + (c - a) * gamma; };
        RaySet set;
        const auto random_ray = [&] {
            const V org = centre + rng.in_box(3.f * size);
            if (rng.chance(0.1)) {
                set.add(org, rng.unit());
            } else {
                const float beta = rng.uniform(-0.2f, 1.2f), gamma = rng.uniform(-0.2f, 1.2f);
                set.aim(org, point(beta, gamma));
            }
        };
        for (int i = 0; i < 1500; ++i) random_ray();
        // Adversarial: through the vertices and along the edges exactly, parallel to the plane
        // (inside it and above it), starting on the plane, axis-aligned.
        const V n = rt::cross(b - a, c - a);
        const V n_unit = rt::dot(n, n) > 0.f ? rt::normalize(n) : V(0, 0, 1);
        for (int i = 0; i < 30; ++i) {
            const V org = centre + rng.in_box(3.f * size);
            for (const V& p : {a, b, c, point(0.5f, 0.f), point(0.f, 0.5f), point(0.5f, 0.5f), centre}) set.aim(org, p);
        }
        for (const V& p : {a, b, c, point(0.5f, 0.f), point(0.f, 0.5f), point(0.5f, 0.5f), centre}) {
            set.aim(p + n_unit * size, p);  // straight down the normal
            set.aim(p - n_unit * size, p);  // from the back
            set.add(p, n_unit);             // starting on the plane
            set.add(p, -n_unit);
        }
        for (const V& e : {b - a, c - b, a - c}) {
            if (!(rt::dot(e, e) > 0.f)) continue;
            const V d = rt::normalize(e);
            set.add(a - d * size, d);                       // along an edge line, in the plane
            set.add(centre - d * size, d);                  // in the plane through the inside
            set.add(centre + n_unit * (0.1f * size) - d * size, d);  // parallel, above
        }
        for (const V& axis : {V(1, 0, 0), V(0, -1, -0.f), V(-0.f, 0, 1), V(-1, -0.f, 0)}) {
            for (const V& p : {a, centre, point(0.5f, 0.5f)}) set.add(p - axis * (2.f * size), axis);
        }
        pad_partial(set, random_ray);
        const AlignedArray<std::int32_t> active = make_active(rng, set.size());
        vary_hits(rng, set,
                  [&](int i) {
                      const auto& k = set.rays.cols;
                      const std::size_t j = std::size_t(i);
                      rt::Ray<float> ray;
                      ray.org = V(k[0][j], k[1][j], k[2][j]);
                      ray.dir = V(k[3][j], k[4][j], k[5][j]);
                      rt::Hit<float> h;
                      return rt::intersect<float>(tri, 0, ray, h, true) ? h.t : inf;
                  },
                  size, active);
        total_rays += set.size();
        const HitsKernel one = [&](const rt::ProbeKernels& k, const rt::ProbeRays& rays, const std::int32_t* act,
                                   rt::ProbeHits hits) { k.triangle_hits(tri.a, tri.b, tri.c, rays, act, hits); };
        check_hits("triangle_hits", seed, set, active, isas, one);
        const rt::Scene scene = scene_of({}, {tri});
        const rt::SceneData data = rt::make_scene_data(scene);
        check_same_answers("closest_hits vs triangle_hits", seed, set, active, isas, one,
                           [&](const rt::ProbeKernels& k, const rt::ProbeRays& rays, const std::int32_t* act,
                               rt::ProbeHits hits) { k.closest_hits(data, rays, act, hits); });
    }
    CHECK(total_rays >= 10000);
}

// ---- closest_hits on a scene ------------------------------------------------------------------

TEST_CASE("closest_hits on a small random scene is bit-equal at every width", "[lanes]") {
    const std::vector<Isa> isas = rt::test::runnable_simd_isas();
    const std::uint32_t seed = 4242u;
    Rng rng(seed);
    rt::Scene scene =
        rt::test::grey_scene("<lanes_test>", rt::CameraSpec{{0, 1, 12}, {0, 0, 0}, {0, 1, 0}, 45.f, 64, 48});
    rt::Spheres& sp = scene.spheres;
    const auto add_sphere = [&](V c, float r) {
        sp.add(c.x, c.y, c.z, r, 0);
    };
    for (int i = 0; i < 12; ++i) add_sphere(rng.in_box(5.f), rng.uniform(0.2f, 1.5f));
    add_sphere(V(sp.cx[0], sp.cy[0], sp.cz[0]), sp.radius[0]);  // id 12 duplicates id 0: ties go to 0
    add_sphere(V(0, 0, 0), 1.f);
    add_sphere(V(0, 0, 0), 1.f);  // 13 and 14 coincide: 14 never wins
    const std::int32_t n_spheres = std::int32_t(sp.size());
    rt::Triangles& tr = scene.triangles;
    const auto add_triangle = [&](V a, V b, V c) {
        tr.ax.push_back(a.x); tr.ay.push_back(a.y); tr.az.push_back(a.z);
        tr.bx.push_back(b.x); tr.by.push_back(b.y); tr.bz.push_back(b.z);
        tr.cx.push_back(c.x); tr.cy.push_back(c.y); tr.cz.push_back(c.z);
        const V nn = rt::cross(b - a, c - a);
        const V u = rt::dot(nn, nn) > 0.f ? rt::normalize(nn) : V(0, 0, 1);
        tr.nx.push_back(u.x); tr.ny.push_back(u.y); tr.nz.push_back(u.z);
        tr.material.push_back(0);
    };
    for (int i = 0; i < 16; ++i) {
        const V o = rng.in_box(5.f);
        add_triangle(o, o + rng.in_box(2.f), o + rng.in_box(2.f));
    }
    add_triangle(V(-20, -3, -20), V(20, -3, -20), V(0, -3, 20));  // floor
    add_triangle(V(tr.ax[0], tr.ay[0], tr.az[0]), V(tr.bx[0], tr.by[0], tr.bz[0]), V(tr.cx[0], tr.cy[0], tr.cz[0]));
    const std::int32_t duplicate_triangle = n_spheres + std::int32_t(tr.size()) - 1;  // copies triangle id n_spheres
    // Two triangles sharing the edge (-1,2,0)-(1,2,0): rays through the edge hit one of them.
    add_triangle(V(-1, 2, 0), V(1, 2, 0), V(0, 3, 0));
    add_triangle(V(1, 2, 0), V(-1, 2, 0), V(0, 1, 0));
    const rt::SceneData data = rt::make_scene_data(scene);

    RaySet set;
    const auto random_ray = [&] {
        const V org = rng.in_box(9.f);
        const int kind = rng.integer(0, 3);
        if (kind == 0) {
            set.add(org, rng.unit());
        } else if (kind == 1) {
            const std::size_t i = std::size_t(rng.integer(0, int(sp.size()) - 1));
            const V w = rng.unit();
            set.aim(org, V(sp.cx[i], sp.cy[i], sp.cz[i]) + w * (sp.radius[i] * rng.uniform(0.f, 1.1f)));
        } else {
            const std::size_t i = std::size_t(rng.integer(0, int(tr.size()) - 1));
            const float beta = rng.uniform(-0.1f, 1.1f), gamma = rng.uniform(-0.1f, 1.1f);
            const V a(tr.ax[i], tr.ay[i], tr.az[i]), b(tr.bx[i], tr.by[i], tr.bz[i]), c(tr.cx[i], tr.cy[i], tr.cz[i]);
            set.aim(org, a + (b - a) * beta + (c - a) * gamma);
        }
    };
    for (int i = 0; i < 10000; ++i) random_ray();
    for (int i = 0; i < 200; ++i) {
        const V from = V(0, 0, 9) + rng.in_box(1.f);
        set.aim(from, rng.in_box(0.5f));  // the coinciding spheres
        set.aim(V(sp.cx[0], sp.cy[0], sp.cz[0]) + rng.unit() * 9.f, V(sp.cx[0], sp.cy[0], sp.cz[0]));
        const V a(tr.ax[0], tr.ay[0], tr.az[0]), b(tr.bx[0], tr.by[0], tr.bz[0]), c(tr.cx[0], tr.cy[0], tr.cz[0]);
        set.aim(rng.in_box(9.f), (a + b + c) / 3.f);                                  // the duplicated triangle
        const float x0 = rng.uniform(-1.f, 1.f), x1 = rng.uniform(-1.f, 1.f);
        set.aim(V(x0, 2.f, 5.f), V(x1, 2.f, 0.f));  // through the shared edge
    }
    for (const V& axis : {V(1, 0, 0), V(0, -1, -0.f), V(-0.f, 0, 1), V(0, 0, -1)})
        for (int i = 0; i < 20; ++i) set.add(rng.in_box(9.f), axis);
    pad_partial(set, random_ray);
    const AlignedArray<std::int32_t> active = make_active(rng, set.size());
    for (int i = 0; i < set.size(); ++i) {
        const std::size_t j = std::size_t(i);
        if (active[j] == 0) {
            set.t[j] = rt::test::from_bits(sentinel_bits);
            set.prim[j] = sentinel_prim;
        } else if (rng.chance(0.1)) {
            set.t[j] = rng.uniform(0.f, 15.f);  // an earlier hit from elsewhere
            set.prim[j] = rng.integer(0, 3);
        }
    }
    int hits_found = 0;
    check_hits("closest_hits", seed, set, active, isas,
               [&](const rt::ProbeKernels& k, const rt::ProbeRays& rays, const std::int32_t* act, rt::ProbeHits hits) {
                   k.closest_hits(data, rays, act, hits);
               },
               [&](const float*, const std::int32_t* prim) {
                   // The tie rule at width 1: a duplicate never beats its lower-id original.
                   int wrong = 0;
                   for (int i = 0; i < set.size(); ++i) {
                       const std::int32_t p = prim[std::size_t(i)];
                       if (active[std::size_t(i)] != 0 && p != set.prim[std::size_t(i)]) ++hits_found;
                       if (p == 12 || p == 14 || p == duplicate_triangle) ++wrong;
                   }
                   CHECK(wrong == 0);
               });
    CAPTURE(hits_found, set.size());
    CHECK(hits_found > set.size() / 4);  // the scene is actually hit, not a test of misses
}

// Regression tests of closest_hits against incoming hits (ProbeHits is in/out). It once compared
// the scene's nearest hit through closer(hit, h.t, 0), as if it were primitive 0: an incoming
// (t = 4, prim 2) lost to sphere 5 at t = 4. The first fix then let any hit at exactly an
// incoming t with prim = no_hit through, although that t is t_max of the open (t_min, t_max).
TEST_CASE("closest_hits keeps the lower-id tie rule against an incoming hit", "[lanes]") {
    rt::Scene scene;
    scene.camera = rt::CameraSpec{{0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 45.f, 16, 16};
    scene.materials.push_back(rt::Material{});
    for (int i = 0; i < 6; ++i) {
        // Ids 0..4 far off to the side; id 5 on the -z axis, nearest point at t = 4 from the origin.
        scene.spheres.add(i < 5 ? 100.f + 10.f * float(i) : 0.f, 0.f, i < 5 ? 0.f : -5.f, 1.f, 0);
    }
    const rt::SceneData data = rt::make_scene_data(scene);
    std::vector<Isa> isas = {Isa::scalar};
    for (Isa isa : rt::test::runnable_simd_isas()) isas.push_back(isa);
    for (Isa isa : isas) {
        CAPTURE(rt::simd::isa_name(isa));
        AlignedArray<float> ox(1), oy(1), oz(1), dx(1), dy(1), dz(1), t(1);
        AlignedArray<std::int32_t> prim(1), active(1);
        dz[0] = -1.f;
        active[0] = 1;
        // Incoming hit at exactly t = 4 held by prim 2 (< 5): it must stay.
        t[0] = 4.f;
        prim[0] = 2;
        const rt::ProbeRays rays{ox.data(), oy.data(), oz.data(), dx.data(), dy.data(), dz.data(), 1};
        rt::probe_kernels(isa).closest_hits(data, rays, active.data(), rt::ProbeHits{t.data(), prim.data()});
        CHECK(t[0] == 4.f);
        CHECK(prim[0] == 2);
        // Held by prim 7 (> 5): sphere 5 takes over.
        t[0] = 4.f;
        prim[0] = 7;
        rt::probe_kernels(isa).closest_hits(data, rays, active.data(), rt::ProbeHits{t.data(), prim.data()});
        CHECK(prim[0] == 5);
        // Incoming t = 4 held by no primitive: that is t_max = 4, and (t_min, t_max) is open, so
        // the sphere exactly at t = 4 is not a hit (as `closer` and sphere_hits decide).
        t[0] = 4.f;
        prim[0] = rt::no_hit;
        rt::probe_kernels(isa).closest_hits(data, rays, active.data(), rt::ProbeHits{t.data(), prim.data()});
        CHECK(t[0] == 4.f);
        CHECK(prim[0] == rt::no_hit);
        // No incoming hit: sphere 5 at t = 4.
        t[0] = inf;
        prim[0] = rt::no_hit;
        rt::probe_kernels(isa).closest_hits(data, rays, active.data(), rt::ProbeHits{t.data(), prim.data()});
        CHECK(t[0] == 4.f);
        CHECK(prim[0] == 5);
    }
}
