// Recording the ray tree of one pixel: the scalar tracer (render/tile.h, whitted.h) run with an observer.
// The tracer's templates are instantiated here at width 1 in a namespace of their own (as each ISA's
// kernels are, simd/isa_namespace.h): the linker keeps one copy of an inline function, and must not
// hand the renderer this file's copies (same code, other inlining).
#define RT_ISA_NAME explain_scalar
#include "render/explain.h"

#include <cmath>
#include <cstring>

#include "core/error.h"
#include "image/image.h"
#include "render/tile.h"

namespace rt {

const char* term_name(Term term) {
    switch (term) {
        case Term::background: return "background";
        case Term::ambient: return "ambient";
        case Term::light: return "light";
        case Term::flat: return "flat";
    }
    return "?";
}

const char* ray_kind_name(RayKind kind) {
    switch (kind) {
        case RayKind::primary: return "primary";
        case RayKind::reflect: return "reflect";
        case RayKind::refract: return "refract";
    }
    return "?";
}

namespace {

Float3 f3(const Vec3<float>& v) { return {v.x, v.y, v.z}; }

bool same_bits(const Vec3<float>& a, const Vec3<float>& b) {
    return std::memcmp(&a.x, &b.x, 4) == 0 && std::memcmp(&a.y, &b.y, 4) == 0 && std::memcmp(&a.z, &b.z, 4) == 0;
}

/// What the observer writes into while one pixel is traced.
struct Recording {
    const Scene* scene = nullptr;
    const SceneData* data = nullptr;
    PixelTrace* trace = nullptr;
    int sample = 0;
    std::vector<int> open;  ///< the latest node at each depth: the parent of the next ray one deeper
    std::vector<std::vector<RayKind>> pending;  ///< per node: spawned rays not yet seen, in trace order
};

/// The recording observer (render/observer.h) at width 1. Its state is a thread-local pointer:
/// the tracer passes the observer as a type, never as an object.
struct Recorder {
    static thread_local Recording* rec;

    static RayNode& node() { return rec->trace->nodes.back(); }

    static void ray(const PathRay<float>& r, const Hit<float>& hit, int depth, bool active) {
        if (!active) return;
        PixelTrace& tr = *rec->trace;
        RayNode n;
        n.sample = rec->sample;
        n.depth = depth;
        if (depth == 0) {
            n.kind = RayKind::primary;
            tr.roots.push_back(int(tr.nodes.size()));
        } else {
            n.parent = rec->open.at(std::size_t(depth - 1));
            std::vector<RayKind>& queue = rec->pending.at(std::size_t(n.parent));
            if (queue.empty()) throw Error("explain: a ray the tracer did not spawn", 1);
            n.kind = queue.front();
            queue.erase(queue.begin());
            const RayNode& parent = tr.nodes[std::size_t(n.parent)];
            const SpawnNote& note = n.kind == RayKind::reflect ? parent.reflect : parent.refract;
            if (!same_bits(r.weight, Vec3<float>(note.weight))) throw Error("explain: spawned ray mismatch", 1);
            tr.nodes[std::size_t(n.parent)].children.push_back(int(tr.nodes.size()));
        }
        n.origin = f3(r.ray.org);
        n.dir = f3(r.ray.dir);
        n.weight = f3(r.weight);
        n.medium = f3(r.medium);
        n.t = hit.t;
        n.prim = hit.prim;
        n.hit = hit.prim != no_hit;
        if (n.hit) {
            const PrimId p = rec->data->ids.decode(hit.prim);
            n.on_sphere = p.kind == kind_ordinal<SphereKind>;
            n.index = p.index;
            n.beer = f3(beer(Vec3<float>(n.medium), hit.t));  // the factor shade() applies (shading/dielectric.h)
        }
        if (rec->open.size() <= std::size_t(depth)) rec->open.resize(std::size_t(depth) + 1);
        rec->open[std::size_t(depth)] = int(tr.nodes.size());
        tr.nodes.push_back(n);
        rec->pending.emplace_back();
    }

    static void surface(const Vec3<float>& p, const Vec3<float>& n, std::int32_t material, bool entering,
                        const Vec3<float>& weight, bool active) {
        if (!active) return;
        RayNode& node = Recorder::node();
        node.point = f3(p);
        node.normal = f3(n);
        node.material = material;
        node.entering = entering;
        node.weight_at_hit = f3(weight);
    }

    static void light(const Light& light, const ShadowRay<float>& sr, const Vec3<float>& n, const Vec3<float>& kd,
                      const Vec3<float>& intensity, bool lit) {
        if (!lit) return;
        const SceneData& data = *rec->data;
        RayNode& node = Recorder::node();
        const MaterialTable& mt = data.materials;
        const auto m = std::size_t(node.material);
        const Vec3<float> ks(mt.ks_r[m], mt.ks_g[m], mt.ks_b[m]);
        const Vec3<float> zero(0.f, 0.f, 0.f), d(node.dir);
        const Vec3<float>& l = sr.ray.dir;
        LightTerm term;
        term.light = int(&light - data.lights.data());
        term.to_light = f3(l);
        term.distance = sr.t_max;
        term.n_dot_l = dot(n, l);
        term.n_dot_h = simd::max(dot(n, normalize(l - d)), 0.f);
        // The renderer's own blinn_phong with one coefficient zeroed gives each half exactly
        // (x + 0 = x): the split is not a second implementation of the formula.
        term.diffuse = f3(blinn_phong(n, l, d, kd, zero, mt.shininess[m], intensity));
        term.specular = f3(blinn_phong(n, l, d, zero, ks, mt.shininess[m], intensity));
        term.contribution = f3(sr.contribution);
        node.lights.push_back(term);
    }

    static void shadow(const ShadowRay<float>& sr, bool blocked, bool lit) {
        if (!lit) return;
        LightTerm& term = node().lights.back();
        term.shadow_tested = true;
        term.blocked = blocked;
        if (blocked) {
            // Which primitive: the nearest hit on the segment (the any-hit query does not say).
            const Hit<float> h = intersect_closest(*rec->data, sr.ray, true);
            if (h.prim != no_hit && h.t < sr.t_max) term.blocker = h.prim;
        }
    }

    static void dielectric(float eta, float cos_outside, float fresnel, float r, bool refracts, bool active) {
        if (!active) return;
        RayNode& node = Recorder::node();
        const auto m = std::size_t(node.material);
        DielectricSplit s;
        s.ior = rec->data->materials.ior[m];
        s.eta = eta;
        s.cos_outside = cos_outside;
        s.fresnel = fresnel;
        s.r = r;
        s.schlick = rec->data->materials.schlick[m] > 0.f;
        s.total_internal_reflection = !refracts;
        node.dielectric = s;
    }

    static void deposit(Term term, const Vec3<float>& color, bool active) {
        if (!active) return;
        RayNode& node = Recorder::node();
        Deposit dep;
        dep.term = term;
        if (term == Term::light) dep.light = node.lights.back().light;
        dep.color = f3(color);
        const float c[3] = {color.x, color.y, color.z};
        for (int k = 0; k < 3; ++k) {
            dep.fixed[std::size_t(k)] = to_fixed(c[k]);  // the film's own rounding (render/film.h)
            node.adds[std::size_t(k)] += dep.fixed[std::size_t(k)];
        }
        node.deposits.push_back(dep);
    }

    static void spawned(const Spawned<float>& s) {
        RayNode& node = Recorder::node();
        const RenderSettings& rs = rec->data->render;
        if (!node.hit || rs.shading == Shading::flat) return;  // shade() returned before spawning
        const Material& mat = rec->scene->materials.at(std::size_t(node.material));
        const bool reflective = mat.type != MaterialType::phong || mat.km.x > 0 || mat.km.y > 0 || mat.km.z > 0;
        if (node.depth >= rs.max_depth) {
            node.reflect.exists = reflective;
            node.refract.exists = node.dielectric.has_value() && !node.dielectric->total_internal_reflection;
            return;  // the tree stops here: no weights were computed
        }
        node.reflect.weight = f3(s.reflect.weight);
        node.reflect.exists = max_component(s.reflect.weight) > 0.f;
        node.reflect.traced = s.reflect_active;
        if (node.dielectric && !node.dielectric->total_internal_reflection) {
            node.refract.weight = f3(s.refract.weight);
            node.refract.exists = max_component(s.refract.weight) > 0.f;
            node.refract.traced = s.refract_active;
        }
        std::vector<RayKind>& queue = rec->pending.back();
        if (s.reflect_active) queue.push_back(RayKind::reflect);
        if (s.refract_active) queue.push_back(RayKind::refract);
    }
};

thread_local Recording* Recorder::rec = nullptr;

}  // namespace

PixelTrace explain_pixel(const Scene& scene, const SceneData& data, int x, int y, std::optional<int> sample) {
    PixelTrace trace;
    trace.x = x;
    trace.y = y;
    trace.samples = scene.render.samples;
    trace.only_sample = sample;
    Recording rec;
    rec.scene = &scene;
    rec.data = &data;
    rec.trace = &trace;
    Recorder::rec = &rec;
    struct Detach {
        ~Detach() { Recorder::rec = nullptr; }
    } detach;

    // A 1x1 tile at the pixel, filled as render_tile_whitted<float> fills a tile (render/tile.h).
    FilmTile film;
    film.reset(x, y, 1, 1);
    RenderCounters counters;
    counters.at(data.render.max_depth + 1);
    const int first = sample.value_or(0), last = sample ? *sample + 1 : data.render.samples;
    for (int s = first; s < last; ++s) {
        rec.sample = s;
        const PathRay<float> rays = primary_rays<float>(data, x, y, 0, std::uint32_t(s));
        float u = 0, v = 0;
        sample_offset<float>(data.sampler, std::uint32_t(y * data.camera.width + x), std::uint32_t(s), u, v);
        trace.offsets.push_back({u, v});
        trace_whitted<float, NoCounters, Recorder>(data, rays, 0, film, counters, true);
    }

    std::array<std::int64_t, 3> recorded{};
    for (const RayNode& n : trace.nodes)
        for (int k = 0; k < 3; ++k) recorded[std::size_t(k)] += n.adds[std::size_t(k)];
    for (int k = 0; k < 3; ++k) trace.sum[std::size_t(k)] = film.sum[std::size_t(k)];
    trace.deposits_match_film = recorded == trace.sum;

    // The renderer's pixel arithmetic (render/renderer.cpp) and the writers' tonemap (image/tonemap.cpp).
    const double inv_samples = sample ? 1.0 : 1.0 / double(scene.render.samples);
    Image pixel;
    pixel.width = pixel.height = 1;
    pixel.rgb = {film_value(trace.sum[0], inv_samples), film_value(trace.sum[1], inv_samples),
                 film_value(trace.sum[2], inv_samples)};
    trace.linear = {pixel.rgb[0], pixel.rgb[1], pixel.rgb[2]};
    const std::vector<std::uint8_t> bytes = to_8bit(pixel, scene.render.tonemap);
    trace.rgb8 = {bytes[0], bytes[1], bytes[2]};
    return trace;
}

}  // namespace rt
