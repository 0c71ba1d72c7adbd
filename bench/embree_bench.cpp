// raylanes against Embree 3 on identical rays (issue 5): closest and any hit through each library's
// BVH on procedural scenes (bench/bench_scenes.h), and the BVH builds. Built only when CMake finds
// Embree (RT_HAVE_EMBREE); results and method in docs/embree-comparison.md.
//
// BM_Agree/<scene>/<rays>         once: hit counts of raylanes (best ISA) and Embree, rays where they
//                                 disagree (and who is right, by a double-precision referee), mean
//                                 |t difference|; fails if > 0.01% of rays disagree
// BM_Trace/<scene>/<rays>/<who>   rays/s; raylanes_<isa> is ProbeKernels::closest_hits / any_hits,
//                                 embree_rtcIntersect1 / rtcOccluded1 one ray per call,
//                                 embree_rtcIntersect16 / rtcOccluded16 packets of 16 (4x4 pixels)
//   .../2threads                  the rays split in two halves on two std::threads (real time)
//                                 incoherent rays: 16 iterations of a 16th of the set each
// BM_Build/<scene>/<who>[/2threads]  BVH build, primitives/s: rt::build_bvh vs rtcCommitScene
//
// Scenes: terrain1M (708^2 x 2 triangles), terrain64k (180^2 x 2), balls4k, balls256k. Ray sets:
// primary (1024^2 camera rays in 4x4 tiles), incoherent (1024^2 random rays in the scene box),
// shadow (one per primary hit facing the point light, to it). Names avoid "sphere" and "triangle": the
// CTest smoke filter (Smoke|sphere|triangle) must not run these (seconds each).
//
// Embree: one device, "threads=1" (so a build is one core; tracing never uses device threads),
// RTC_SCENE_FLAG_NONE, RTC_BUILD_QUALITY_MEDIUM, balls as RTC_GEOMETRY_TYPE_SPHERE_POINT.
// RT_EMBREE_CONFIG in the environment is appended to the device config (e.g. "isa=avx2",
// "verbose=1" to print the ISA Embree picked).
#include <embree3/rtcore.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench/bench_common.h"
#include "bench/bench_scenes.h"
#include "probes/probes.h"
#include "render/scene_data.h"

namespace {

using rt::bench::BenchScene;
using rt::bench::RaySet;
using rt::simd::Isa;
template <class T>
using Array = rt::simd::AlignedArray<T>;

constexpr float inf = std::numeric_limits<float>::infinity();

enum class Rays { primary, incoherent, shadow };
const char* rays_name(Rays r) {
    return r == Rays::primary ? "primary" : r == Rays::incoherent ? "incoherent" : "shadow";
}

/// Who traces: raylanes' kernel table at one ISA, or Embree one ray or 16 rays per call.
enum class Api { raylanes, embree1, embree16 };

struct SceneSpec {
    const char* name;
    bool terrain;
    int size;  // terrain: cells per side; balls: count
};
const SceneSpec scene_specs[] = {
    {"terrain1M", true, 708}, {"terrain64k", true, 180}, {"balls4k", false, 4096}, {"balls256k", false, 262144}};

BenchScene make_bench_scene(const SceneSpec& s) {
    return s.terrain ? rt::bench::terrain_scene(s.name, s.size) : rt::bench::balls_scene(s.name, s.size, 5489u);
}

// ---- Embree -------------------------------------------------------------------------------

void embree_error(void*, RTCError code, const char* message) {
    std::fprintf(stderr, "embree error %d: %s\n", int(code), message);
}

std::string device_config(int threads) {
    std::string config = "threads=" + std::to_string(threads);
    if (const char* extra = std::getenv("RT_EMBREE_CONFIG")) config += std::string(",") + extra;
    return config;
}

RTCDevice new_device(int threads) {
    RTCDevice d = rtcNewDevice(device_config(threads).c_str());
    if (d == nullptr) {
        std::fprintf(stderr, "rtcNewDevice failed: %d\n", int(rtcGetDeviceError(nullptr)));
        std::abort();
    }
    rtcSetDeviceErrorFunction(d, embree_error, nullptr);
    return d;
}

/// The process's device. Embree sizes its TBB pool to the largest "threads" of all live
/// devices, so this one stays at 1 and the 2-thread build makes (and drops) its own.
RTCDevice device() {
    static const RTCDevice d = new_device(1);
    return d;
}

/// The scene's primitives as Embree geometry buffers (shared, not copied by Embree).
struct EmbreeInput {
    std::vector<float> points;  ///< x, y, z, r per ball (RTC_FORMAT_FLOAT4)
};

EmbreeInput embree_input(const BenchScene& b) {
    EmbreeInput in;
    const rt::Spheres& s = b.scene.spheres;
    in.points.reserve(4 * s.size());
    for (std::size_t i = 0; i < s.size(); ++i) in.points.insert(in.points.end(), {s.cx[i], s.cy[i], s.cz[i], s.radius[i]});
    return in;
}

/// Builds and commits the Embree scene of `b`: balls (if any) as geometry 0, then the mesh.
RTCScene embree_scene(RTCDevice dev, const BenchScene& b, const EmbreeInput& in) {
    RTCScene scene = rtcNewScene(dev);
    rtcSetSceneFlags(scene, RTC_SCENE_FLAG_NONE);
    rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_MEDIUM);
    if (!in.points.empty()) {
        RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_SPHERE_POINT);
        rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, in.points.data(), 0,
                                   4 * sizeof(float), in.points.size() / 4);
        rtcCommitGeometry(g);
        rtcAttachGeometry(scene, g);
        rtcReleaseGeometry(g);
    }
    if (!b.indices.empty()) {
        RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
        rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, b.vertices.data(), 0,
                                   3 * sizeof(float), b.vertices.size() / 3);
        rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, b.indices.data(), 0,
                                   3 * sizeof(std::uint32_t), b.indices.size() / 3);
        rtcCommitGeometry(g);
        rtcAttachGeometry(scene, g);
        rtcReleaseGeometry(g);
    }
    rtcCommitScene(scene);
    return scene;
}

// ---- a workload: one scene, both libraries' structures, three ray sets ------------------------

/// Per-ray answers: closest hit (t, prim as raylanes numbers primitives; -1 = miss) or occluded.
struct Results {
    Array<float> t;
    Array<std::int32_t> prim, occluded;
    explicit Results(int n) : t(std::size_t(n)), prim(std::size_t(n)), occluded(std::size_t(n)) {}
};

struct Workload {
    BenchScene bench;
    rt::SceneData data;
    EmbreeInput embree_in;
    RTCScene embree = nullptr;
    std::int32_t id_offset[2] = {0, 0};  // raylanes id = Embree primID + id_offset[geomID]
    RaySet rays[3];
    Array<std::int32_t> active;  // all ones, as long as the longest set

    Workload(const Workload&) = delete;
    Workload& operator=(const Workload&) = delete;
    explicit Workload(const SceneSpec& spec) : bench(make_bench_scene(spec)) {
        data = rt::make_scene_data(bench.scene, 2);
        embree_in = embree_input(bench);
        embree = embree_scene(device(), bench, embree_in);
        const auto n_spheres = std::int32_t(bench.scene.spheres.size());
        id_offset[1] = n_spheres;  // the mesh is geometry 1 when there are balls, else 0 (offset 0)
        rays[0] = rt::bench::primary_rays(data.camera);
        rays[1] = rt::bench::incoherent_rays(bench, rays[0].count, 1234u);
        active.reset(std::size_t(rays[0].count));
        for (int i = 0; i < rays[0].count; ++i) active[std::size_t(i)] = 1;
        // Shadow rays start at raylanes' primary hits (widest ISA; every ISA gives the same bits).
        Results primary(rays[0].count);
        trace_primary(primary);
        rays[2] = rt::bench::shadow_rays(bench, rays[0], primary.t.data(), primary.prim.data());
    }
    ~Workload() {
        if (embree != nullptr) rtcReleaseScene(embree);
    }
    void trace_primary(Results& r) const {
        const RaySet& p = rays[0];
        for (int i = 0; i < p.count; ++i) {
            r.t[std::size_t(i)] = p.t_max[std::size_t(i)];
            r.prim[std::size_t(i)] = -1;
        }
        rt::probe_kernels(rt::simd::best_isa()).closest_hits(data, p.probe(0, p.count), active.data(),
                                                           {r.t.data(), r.prim.data()});
    }
    [[nodiscard]] const RaySet& set(Rays r) const { return rays[int(r)]; }
};

/// The workload of `spec`, built on first use. One at a time: benchmarks are registered scene
/// by scene, so each is built once per run (a 1M-triangle workload is ~0.5 GB).
Workload& workload(const SceneSpec& spec) {
    static std::unique_ptr<Workload> current;
    static std::string name;
    if (!current || name != spec.name) {
        current.reset();
        current = std::make_unique<Workload>(spec);
        name = spec.name;
    }
    return *current;
}

// ---- tracing one range of rays --------------------------------------------------------------

void raylanes_trace(const rt::ProbeKernels& k, const Workload& w, Rays which, int first, int n, Results& out) {
    const RaySet& r = w.set(which);
    const rt::ProbeRays rays = r.probe(first, n);
    const auto f = std::size_t(first);
    if (which == Rays::shadow) {
        k.any_hits(w.data, rays, r.t_max.data() + f, w.active.data() + f, out.occluded.data() + f);
        return;
    }
    // closest_hits keeps a hit only if nearer than the incoming t: start every ray at t_max.
    std::memcpy(out.t.data() + f, r.t_max.data() + f, std::size_t(n) * sizeof(float));
    std::fill_n(out.prim.data() + f, n, -1);
    k.closest_hits(w.data, rays, w.active.data() + f, {out.t.data() + f, out.prim.data() + f});
}

RTCIntersectContext context(Rays which) {
    RTCIntersectContext c;
    rtcInitIntersectContext(&c);
    c.flags = which == Rays::incoherent ? RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT : RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    return c;
}

void embree1_trace(const Workload& w, Rays which, int first, int n, Results& out) {
    const RaySet& r = w.set(which);
    RTCIntersectContext ctx = context(which);
    for (int i = first; i < first + n; ++i) {
        const auto k = std::size_t(i);
        RTCRayHit rh;
        rh.ray.org_x = r.ox[k]; rh.ray.org_y = r.oy[k]; rh.ray.org_z = r.oz[k];
        rh.ray.dir_x = r.dx[k]; rh.ray.dir_y = r.dy[k]; rh.ray.dir_z = r.dz[k];
        rh.ray.tnear = 0.f;
        rh.ray.tfar = r.t_max[k];
        rh.ray.time = 0.f;
        rh.ray.mask = 0xFFFFFFFFu;
        rh.ray.id = 0;
        rh.ray.flags = 0;
        if (which == Rays::shadow) {
            rtcOccluded1(w.embree, &ctx, &rh.ray);
            out.occluded[k] = rh.ray.tfar < 0.f ? 1 : 0;  // Embree sets tfar = -inf when blocked
            continue;
        }
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(w.embree, &ctx, &rh);
        const bool hit = rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
        out.t[k] = rh.ray.tfar;
        out.prim[k] = hit ? std::int32_t(rh.hit.primID) + w.id_offset[rh.hit.geomID] : -1;
    }
}

void embree16_trace(const Workload& w, Rays which, int first, int n, Results& out) {
    const RaySet& r = w.set(which);
    RTCIntersectContext ctx = context(which);
    RTCRayHit16 rh;  // RTC_ALIGN(64) in rtcore_ray.h
    alignas(64) int valid[16];
    const auto copy = [](float* to, const Array<float>& from, std::size_t i) {
        std::memcpy(to, from.data() + i, 16 * sizeof(float));  // arrays are padded: never reads past the end
    };
    for (int p = first; p < first + n; p += 16) {
        const auto k = std::size_t(p);
        const int live = std::min(16, first + n - p);
        for (int l = 0; l < 16; ++l) {
            valid[l] = l < live ? -1 : 0;
            rh.ray.tnear[l] = 0.f;
            rh.ray.time[l] = 0.f;
            rh.ray.mask[l] = 0xFFFFFFFFu;
            rh.ray.id[l] = 0;
            rh.ray.flags[l] = 0;
            rh.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
            rh.hit.instID[0][l] = RTC_INVALID_GEOMETRY_ID;
        }
        copy(rh.ray.org_x, r.ox, k); copy(rh.ray.org_y, r.oy, k); copy(rh.ray.org_z, r.oz, k);
        copy(rh.ray.dir_x, r.dx, k); copy(rh.ray.dir_y, r.dy, k); copy(rh.ray.dir_z, r.dz, k);
        copy(rh.ray.tfar, r.t_max, k);
        if (which == Rays::shadow) {
            rtcOccluded16(valid, w.embree, &ctx, &rh.ray);
            for (int l = 0; l < live; ++l) out.occluded[k + std::size_t(l)] = rh.ray.tfar[l] < 0.f ? 1 : 0;
            continue;
        }
        rtcIntersect16(valid, w.embree, &ctx, &rh);
        for (int l = 0; l < live; ++l) {
            const std::uint32_t g = rh.hit.geomID[l];
            out.t[k + std::size_t(l)] = rh.ray.tfar[l];
            out.prim[k + std::size_t(l)] =
                g != RTC_INVALID_GEOMETRY_ID ? std::int32_t(rh.hit.primID[l]) + w.id_offset[g] : -1;
        }
    }
}

/// Flush-to-zero and denormals-are-zero on this thread while it lives, as Embree asks of
/// every thread that calls it (its verbose start-up warns without them); restored after.
class EmbreeFpMode {
public:
    EmbreeFpMode() : saved_(_mm_getcsr()) {
        _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
        _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
    }
    ~EmbreeFpMode() { _mm_setcsr(saved_); }
    EmbreeFpMode(const EmbreeFpMode&) = delete;
    EmbreeFpMode& operator=(const EmbreeFpMode&) = delete;

private:
    unsigned saved_;
};

void trace(Api api, Isa isa, const Workload& w, Rays which, int first, int n, Results& out) {
    std::optional<EmbreeFpMode> fp;
    if (api != Api::raylanes) fp.emplace();
    switch (api) {
        case Api::raylanes: raylanes_trace(rt::probe_kernels(isa), w, which, first, n, out); break;
        case Api::embree1: embree1_trace(w, which, first, n, out); break;
        case Api::embree16: embree16_trace(w, which, first, n, out); break;
    }
}

/// Rays [first, first + n) of the set (first a multiple of 16), on one thread or split in two
/// halves (the first a multiple of 16 long).
void trace_range(Api api, Isa isa, const Workload& w, Rays which, int first, int n, int threads, Results& out) {
    if (threads == 1) {
        trace(api, isa, w, which, first, n, out);
        return;
    }
    const int half = (n / 2 + 15) / 16 * 16;
    std::thread second([&] { trace(api, isa, w, which, first + half, n - half, out); });
    trace(api, isa, w, which, first, half, out);
    second.join();
}

void trace_all(Api api, Isa isa, const Workload& w, Rays which, int threads, Results& out) {
    trace_range(api, isa, w, which, 0, w.set(which).count, threads, out);
}

/// Incoherent rays are traced a 16th of the set per iteration, in order, 16 iterations per run:
/// every API traces the whole set once, and no iteration takes a second (docs/benchmarks.md's < 1 s rule
/// for benchmarks; raylanes' packets do about 0.2 Mrays/s on balls256k).
constexpr int incoherent_slices = 16;

/// Rays that hit (closest) or are blocked (shadow).
int count_hits(const Results& r, Rays which, int count) {
    int n = 0;
    for (int i = 0; i < count; ++i)
        n += which == Rays::shadow ? r.occluded[std::size_t(i)] != 0 : r.prim[std::size_t(i)] >= 0;
    return n;
}

const char* api_name(Api api, Rays which) {
    const bool shadow = which == Rays::shadow;
    switch (api) {
        case Api::raylanes: return "raylanes";
        case Api::embree1: return shadow ? "embree_rtcOccluded1" : "embree_rtcIntersect1";
        case Api::embree16: return shadow ? "embree_rtcOccluded16" : "embree_rtcIntersect16";
    }
    return "";
}

// ---- benchmarks -------------------------------------------------------------------------------

void BM_Trace(benchmark::State& state, const SceneSpec& spec, Rays which, Api api, Isa isa, int threads) {
    if (api == Api::raylanes && !rt::bench::isa_available(state, isa)) return;
    const Workload& w = workload(spec);
    const int count = w.set(which).count;
    Results out(count);
    const int slices = which == Rays::incoherent ? incoherent_slices : 1;
    const int slice = (count / slices + 15) / 16 * 16;
    std::int64_t traced = 0;
    int k = 0;
    for (auto _ : state) {
        const int first = std::min(count, slice * (k++ % slices)), n = std::min(slice, count - first);
        trace_range(api, isa, w, which, first, n, threads, out);
        traced += n;
        benchmark::ClobberMemory();
    }
    const int hits = count_hits(out, which, count);
    state.SetItemsProcessed(traced);
    state.counters["rays"] = count;
    state.counters["hits"] = hits;
    std::string who = api == Api::raylanes ? std::string(rt::simd::isa_name(isa)) + " x" +
                                                 std::to_string(rt::probe_kernels(isa).lanes)
                                           : api_name(api, which);
    state.SetLabel(who + ", " + std::to_string(hits) + (which == Rays::shadow ? " occluded" : " hits") + ", rays/s");
}

// ---- a double-precision referee for rays the two libraries answer differently ----------------

struct Ray64 {
    double o[3], d[3];
};
Ray64 ray64(const RaySet& r, int i) {
    const auto k = std::size_t(i);
    return {{r.ox[k], r.oy[k], r.oz[k]}, {r.dx[k], r.dy[k], r.dz[k]}};
}

/// Nearest t > 0 where the ray meets primitive `id` (raylanes numbering), in double; -1 if none.
/// Spheres by the perpendicular-distance form (no cancellation); triangles by Moeller-Trumbore
/// with the edges included.
double exact_t(const Workload& w, const Ray64& ray, std::int32_t id) {
    const rt::Spheres& s = w.bench.scene.spheres;
    const auto n_spheres = std::int32_t(s.size());
    const double* o = ray.o;
    const double* d = ray.d;
    if (id < n_spheres) {
        const auto q = std::size_t(id);
        const double c[3] = {double(s.cx[q]) - o[0], double(s.cy[q]) - o[1], double(s.cz[q]) - o[2]};
        const double dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        const double proj = (c[0] * d[0] + c[1] * d[1] + c[2] * d[2]) / dd;
        const double p[3] = {c[0] - proj * d[0], c[1] - proj * d[1], c[2] - proj * d[2]};
        const double r = s.radius[q], l2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
        if (l2 > r * r) return -1;
        const double td = std::sqrt((r * r - l2) / dd);
        return proj - td > 0 ? proj - td : proj + td > 0 ? proj + td : -1;
    }
    const rt::Triangles& t = w.bench.scene.triangles;
    const auto q = std::size_t(id - n_spheres);
    const double a[3] = {t.ax[q], t.ay[q], t.az[q]};
    const double e1[3] = {t.bx[q] - a[0], t.by[q] - a[1], t.bz[q] - a[2]};
    const double e2[3] = {t.cx[q] - a[0], t.cy[q] - a[1], t.cz[q] - a[2]};
    const auto cross = [](const double* x, const double* y, double* z) {
        z[0] = x[1] * y[2] - x[2] * y[1];
        z[1] = x[2] * y[0] - x[0] * y[2];
        z[2] = x[0] * y[1] - x[1] * y[0];
    };
    const auto dot = [](const double* x, const double* y) { return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]; };
    double pv[3], qv[3];
    cross(d, e2, pv);
    const double det = dot(e1, pv);
    if (det == 0) return -1;
    const double tv[3] = {o[0] - a[0], o[1] - a[1], o[2] - a[2]};
    const double u = dot(tv, pv) / det;
    cross(tv, e1, qv);
    const double v = dot(d, qv) / det, tt = dot(e2, qv) / det;
    return u >= 0 && v >= 0 && u + v <= 1 && tt > 0 ? tt : -1;
}

/// Who the referee sides with on rays whose closest answers differ: it recomputes, in double, the
/// primitives each library reported (a candidate that misses in double was a false hit; of two
/// real candidates the nearer is right; equal distances, a shared edge, are ties).
struct Verdicts {
    int raylanes_wrong = 0, embree_wrong = 0, ties = 0;
};
Verdicts referee_closest(const Workload& w, const RaySet& r, const Results& rl, const Results& em) {
    Verdicts v;
    for (int i = 0; i < r.count; ++i) {
        const std::int32_t a = rl.prim[std::size_t(i)], b = em.prim[std::size_t(i)];
        if (a == b) continue;
        const Ray64 ray = ray64(r, i);
        const double ta = a >= 0 ? exact_t(w, ray, a) : -1, tb = b >= 0 ? exact_t(w, ray, b) : -1;
        if (a >= 0 && ta < 0) ++v.raylanes_wrong;
        if (b >= 0 && tb < 0) ++v.embree_wrong;
        if ((a >= 0 && ta < 0) || (b >= 0 && tb < 0)) continue;
        if (a < 0) ++v.raylanes_wrong;  // missed a real hit
        else if (b < 0) ++v.embree_wrong;
        else if (std::abs(ta - tb) <= 1e-9 * std::max(1.0, ta)) ++v.ties;
        else ++(ta < tb ? v.embree_wrong : v.raylanes_wrong);
    }
    return v;
}

/// The same for shadow rays, by brute force over every primitive (so only for a few rays).
Verdicts referee_shadow(const Workload& w, const RaySet& r, const Results& rl, const Results& em, int max_rays) {
    Verdicts v;
    const auto prims = std::int32_t(w.bench.scene.spheres.size() + w.bench.scene.triangles.size());
    for (int i = 0, checked = 0; i < r.count && checked < max_rays; ++i) {
        const bool a = rl.occluded[std::size_t(i)] != 0, b = em.occluded[std::size_t(i)] != 0;
        if (a == b) continue;
        ++checked;
        const Ray64 ray = ray64(r, i);
        const double t_max = r.t_max[std::size_t(i)];
        bool blocked = false;
        for (std::int32_t id = 0; id < prims && !blocked; ++id) {
            const double t = exact_t(w, ray, id);
            blocked = t > 0 && t < t_max;
        }
        ++(a == blocked ? v.embree_wrong : v.raylanes_wrong);
    }
    return v;
}

/// Per-ray comparison of raylanes (widest ISA) with Embree's rtcIntersect16/rtcOccluded16, plus
/// the internal consistency of each side (every raylanes ISA, Embree 1-ray vs 16-ray).
void BM_Agree(benchmark::State& state, const SceneSpec& spec, Rays which) {
    const Workload& w = workload(spec);
    const int count = w.set(which).count;
    Results rl(count), em(count), em1(count), other(count);
    for (auto _ : state) {
        trace_all(Api::raylanes, rt::simd::best_isa(), w, which, 1, rl);
        trace_all(Api::embree16, Isa::scalar, w, which, 1, em);
        trace_all(Api::embree1, Isa::scalar, w, which, 1, em1);
    }
    const bool shadow = which == Rays::shadow;
    const auto hit = [&](const Results& r, int i) {
        return shadow ? r.occluded[std::size_t(i)] != 0 : r.prim[std::size_t(i)] >= 0;
    };
    int differ = 0, other_prim = 0, both = 0, embree_1_vs_16 = 0, isa_diffs = 0;
    double sum_dt = 0, max_dt = 0;
    for (int i = 0; i < count; ++i) {
        const auto k = std::size_t(i);
        differ += hit(rl, i) != hit(em, i);
        embree_1_vs_16 += hit(em1, i) != hit(em, i);
        if (!shadow && hit(rl, i) && hit(em, i)) {
            ++both;
            other_prim += rl.prim[k] != em.prim[k];
            const double dt = std::abs(double(rl.t[k]) - double(em.t[k]));
            sum_dt += dt;
            max_dt = std::max(max_dt, dt);
        }
    }
    for (Isa isa : rt::bench::all_isas) {
        if (!rt::simd::cpu_supports(isa) || isa == rt::simd::best_isa()) continue;
        trace_all(Api::raylanes, isa, w, which, 1, other);
        for (int i = 0; i < count; ++i) {
            const auto k = std::size_t(i);
            isa_diffs += shadow ? other.occluded[k] != rl.occluded[k]
                                : (other.prim[k] != rl.prim[k] || std::memcmp(&other.t[k], &rl.t[k], 4) != 0);
        }
    }
    const Verdicts v = shadow ? referee_shadow(w, w.set(which), rl, em, 200) : referee_closest(w, w.set(which), rl, em);
    const int hits_rl = count_hits(rl, which, count), hits_em = count_hits(em, which, count);
    const double share = double(differ) / count;
    state.counters["rays"] = count;
    state.counters["hits_raylanes"] = hits_rl;
    state.counters["hits_embree"] = hits_em;
    state.counters["differ"] = differ;
    state.counters["differ_pct"] = 100.0 * share;
    state.counters["other_prim"] = other_prim;
    state.counters["mean_abs_dt"] = both > 0 ? sum_dt / both : 0;
    state.counters["max_abs_dt"] = max_dt;
    state.counters["isa_diffs"] = isa_diffs;
    state.counters["raylanes_wrong"] = v.raylanes_wrong;
    state.counters["embree_wrong"] = v.embree_wrong;
    state.counters["embree_1_vs_16"] = embree_1_vs_16;
    std::ostringstream label;
    label << count << " rays: raylanes " << hits_rl << ", embree " << hits_em << (shadow ? " occluded" : " hits")
          << "; " << differ << " rays differ";
    if (!shadow) label << ", " << other_prim << " other prim, mean |dt| " << (both > 0 ? sum_dt / both : 0);
    label << "; double-precision referee: raylanes wrong on " << v.raylanes_wrong << ", embree on "
          << v.embree_wrong << (shadow ? " (first 200 differing rays)" : "") << ", ties " << v.ties
          << "; raylanes ISAs differ on " << isa_diffs << ", embree 1 vs 16 on " << embree_1_vs_16;
    state.SetLabel(label.str());
    if (share > 1e-4) state.SkipWithError(("over 0.01% of rays disagree: " + label.str()).c_str());
}

/// One BVH build per iteration on `threads` threads; items = primitives.
void BM_Build(benchmark::State& state, const SceneSpec& spec, bool embree, int threads) {
    const Workload& w = workload(spec);
    const rt::Scene& s = w.bench.scene;
    RTCDevice dev = embree ? (threads == 1 ? device() : new_device(threads)) : nullptr;
    rt::BvhStats stats;
    for (auto _ : state) {
        if (embree) {
            RTCScene scene = embree_scene(dev, w.bench, w.embree_in);
            rtcReleaseScene(scene);
        } else {
            // The binary SAH build and its collapse into the 8-wide tree the kernels traverse
            // (Embree's commit also builds its BVH8 from scratch).
            const rt::Bvh bvh = rt::build_bvh(s.primitives(), threads);
            const rt::WideBvh wide = rt::collapse_bvh(bvh, s.primitives());
            stats = bvh.stats;
            benchmark::DoNotOptimize(wide.nodes.data());
        }
    }
    if (dev != nullptr && threads != 1) rtcReleaseDevice(dev);
    const auto prims = std::int64_t(s.spheres.size() + s.triangles.size());
    state.SetItemsProcessed(std::int64_t(state.iterations()) * prims);
    state.counters["prims"] = double(prims);
    if (!embree) {
        state.counters["nodes"] = double(stats.nodes);
        state.counters["mean_leaf"] = stats.mean_leaf;
        state.counters["depth"] = double(stats.depth);
        state.counters["sah_cost"] = stats.sah_cost;
    }
    state.SetLabel(std::string(embree ? "rtcCommitScene" : "rt::build_bvh + collapse_bvh") + ", " + std::to_string(threads) +
                   " thread(s), prims/s");
}

void register_embree() {
    for (const SceneSpec& spec : scene_specs) {
        const std::string scene = spec.name;
        for (Rays which : {Rays::primary, Rays::incoherent, Rays::shadow})
            benchmark::RegisterBenchmark(("BM_Agree/" + scene + "/" + rays_name(which)).c_str(), BM_Agree, spec, which)
                ->Iterations(1)->Unit(benchmark::kMillisecond);
        for (Rays which : {Rays::primary, Rays::incoherent, Rays::shadow}) {
            const std::string base = "BM_Trace/" + scene + "/" + rays_name(which) + "/";
            // One thread: CPU time. Two threads (the widest raylanes ISAs, both Embree APIs): wall time.
            const auto add = [&](const std::string& who, Api api, Isa isa, int threads) {
                auto* b = benchmark::RegisterBenchmark((base + who + (threads == 2 ? "/2threads" : "")).c_str(),
                                                       BM_Trace, spec, which, api, isa, threads);
                b->Unit(benchmark::kMillisecond);
                if (which == Rays::incoherent) b->Iterations(incoherent_slices);
                if (threads == 2) b->UseRealTime();
            };
            for (Isa isa : rt::bench::all_isas) add(std::string("raylanes_") + rt::simd::isa_name(isa), Api::raylanes, isa, 1);
            for (Api api : {Api::embree1, Api::embree16}) add(api_name(api, which), api, Isa::scalar, 1);
            for (Isa isa : {Isa::avx2, Isa::avx512})
                add(std::string("raylanes_") + rt::simd::isa_name(isa), Api::raylanes, isa, 2);
            for (Api api : {Api::embree1, Api::embree16}) add(api_name(api, which), api, Isa::scalar, 2);
        }
        for (int threads : {1, 2})
            for (bool embree : {false, true}) {
                const std::string name = "BM_Build/" + scene + (embree ? "/embree" : "/raylanes") +
                                         (threads == 2 ? "/2threads" : "");
                auto* b = benchmark::RegisterBenchmark(name.c_str(), BM_Build, spec, embree, threads);
                b->Unit(benchmark::kMillisecond);
                if (threads == 2) b->UseRealTime();
            }
    }
}

const bool registered = (register_embree(), true);

}  // namespace
