// Path rays and shading of one bounce (Whitted 1980; FoCG 4.5-4.8, 13.1): what a hit deposits
// on the film, which shadow rays it casts, and which reflect/refract rays it spawns.
#pragma once

#include "render/film.h"
#include "render/intersect.h"
#include "render/observer.h"
#include "shading/area_light.h"
#include "shading/blinn_phong.h"
#include "shading/checker.h"
#include "shading/dielectric.h"
#include "shading/mirror.h"
#include "shading/smooth_normal.h"

namespace rt {
RT_ISA_BEGIN

/// A ray of the Whitted tree with what travels along it: `weight` is the product of the
/// coefficients on its path (throughput), `medium` the Beer attenuation of the medium it
/// travels through (0 in vacuum), `pixel` the film pixel it adds to.
template <class Float>
struct PathRay {
    using float_type = Float;
    Ray<Float> ray;
    Vec3<Float> weight, medium;
    simd::Int<Float> pixel;
};

/// A shadow ray towards one light; `contribution` lands on the film if nothing blocks it.
template <class Float>
struct ShadowRay {
    using float_type = Float;
    Ray<Float> ray;
    Float t_max;
    Vec3<Float> contribution;
    simd::Int<Float> pixel;
};

/// The rays one bounce spawns, each with the lanes where it exists.
template <class Float>
struct Spawned {
    PathRay<Float> reflect, refract;
    simd::Mask<Float> reflect_active, refract_active;
};

template <class Float>
[[nodiscard]] RT_INLINE Vec3<Float> gather3(const std::vector<float>& x, const std::vector<float>& y,
                                         const std::vector<float>& z, const simd::Int<Float>& i) {
    return {simd::gather<Float>(x.data(), i), simd::gather<Float>(y.data(), i), simd::gather<Float>(z.data(), i)};
}

/// Material fields per lane.
/// SIMD: when every live lane hit the same material (the common case in a coherent packet or a
/// wavefront bin) a field is one broadcast, not a lane-by-lane gather; the live lanes get the
/// same bits either way. The accessors are RT_INLINE: left to GCC, whether shade() inlines them
/// depends on what else its translation unit holds (docs/benchmarks.md, "The kernel table without the probes").
template <class Float>
class MaterialLanes {
public:
    MaterialLanes(const simd::Int<Float>& index, const simd::Mask<Float>& active) : index_(index) {
        const std::uint32_t bits = simd::bitmask(active);
        first_ = bits ? simd::lane(index, __builtin_ctz(bits)) : 0;
        uniform_ = simd::all(!active || simd::float_mask<Float>(index == simd::Int<Float>(first_)));
    }
    [[nodiscard]] RT_INLINE Float operator()(const std::vector<float>& column) const {
        return uniform_ ? Float(column[std::size_t(first_)]) : simd::gather<Float>(column.data(), index_);
    }
    [[nodiscard]] RT_INLINE simd::Int<Float> operator()(const std::vector<std::int32_t>& column) const {
        return uniform_ ? simd::Int<Float>(column[std::size_t(first_)]) : simd::gather<Float>(column.data(), index_);
    }
    [[nodiscard]] RT_INLINE Vec3<Float> operator()(const std::vector<float>& x, const std::vector<float>& y,
                                                   const std::vector<float>& z) const {
        return {(*this)(x), (*this)(y), (*this)(z)};
    }

private:
    simd::Int<Float> index_;
    std::int32_t first_ = 0;
    bool uniform_ = true;
};

/// Each lane's `plain` colour (its material's kd or ka), or, where that material has a checker
/// (`c`), the checker at hit point `p` with `plain` as its colour a. Scenes without checkers
/// return `plain` untouched.
template <class Float>
[[nodiscard]] RT_INLINE Vec3<Float> textured(const MaterialLanes<Float>& fetch, const CheckerColumns& c,
                                          const Vec3<Float>& p, const Vec3<Float>& plain,
                                          const simd::Mask<Float>& active) {
    if (!c.any) return plain;
    const Float size = fetch(c.size);
    const simd::Mask<Float> on = active && size > Float(0.f);
    if (simd::none(on)) return plain;
    const Vec3<Float> b = fetch(c.b_r, c.b_g, c.b_b);
    return select(on, checker(p, simd::select(on, size, Float(1.f)), plain, b), plain);
}

/// Adds `color` to the pixels of the lanes in `active` and tells the observer it is a `term`.
template <class Observer, class Float>
RT_INLINE void add_term(FilmTile& film, Term term, const simd::Int<Float>& pixel, const Vec3<Float>& color,
                        const simd::Mask<Float>& active) {
    Observer::deposit(term, color, active);
    deposit(film, pixel, color, active);
}

/// Offset of a new ray's origin from the surface, relative to the point's magnitude, so that
/// it does not hit the surface it leaves.
template <class Float>
[[nodiscard]] inline Float surface_epsilon(const Vec3<Float>& p) {
    return Float(1e-4f) * (Float(1.f) + max_component(Vec3<Float>(simd::abs(p.x), simd::abs(p.y), simd::abs(p.z))));
}

/// Shades the rays in `active` after their closest-hit query returned `hit`: escaped rays add
/// the background; hits add ambient and flat terms directly and hand one shadow ray per light
/// to `cast_shadow(ShadowRay, lanes)`; returns the reflect/refract rays of this bounce
/// (none at depth == max_depth, none below min_weight). `Observer` hears what it computes
/// (render/observer.h); the default hears nothing.
template <class Observer = NullObserver, class Float, class CastShadow>
[[nodiscard]] inline Spawned<Float> shade(const SceneData& scene, const PathRay<Float>& in, const Hit<Float>& hit,
                                          int depth, FilmTile& film, CastShadow&& cast_shadow,
                                          simd::Mask<Float> active) {
    using Int = simd::Int<Float>;
    using V = Vec3<Float>;
    const Float zero(0.f), one(1.f);
    const V zero3(zero, zero, zero);
    const RenderSettings& rs = scene.render;
    Spawned<Float> out;
    out.reflect_active = simd::Mask<Float>(false);
    out.refract_active = simd::Mask<Float>(false);

    const simd::Mask<Float> escaped = active && simd::float_mask<Float>(hit.prim == Int(no_hit));
    // SIMD: Beer's factor is 1 in every channel whose attenuation is not > 0 (shading/dielectric.h),
    // and w * 1 is w, so a packet none of whose lanes travels through a medium (every camera
    // packet, every ray reflected outside) skips the six exps, and one without an escaped lane
    // the background term: the same bits. The scalar reference (width 1) evaluates both as
    // written, every time.
    constexpr bool reference = simd::is_scalar<Float>;
    const bool in_medium =
        reference || simd::any(active && (in.medium.x > zero || in.medium.y > zero || in.medium.z > zero));
    if (reference || simd::any(escaped)) {
        // Beer's law over the ray's whole length: an escaped ray inside a medium is absorbed.
        const V escaped_weight = in_medium ? in.weight * beer(in.medium, Float(__builtin_inff())) : in.weight;
        add_term<Observer>(film, Term::background, in.pixel, escaped_weight * V(rs.background), escaped);
        active = active && !escaped;
        if (simd::none(active)) return out;
    }

    const V weight = in_medium ? in.weight * beer(in.medium, hit.t) : in.weight;
    const V& d = in.ray.dir;
    const V p = in.ray.org + d * hit.t;

    // Surface: the kind of each lane's primitive and its index among that kind (geometry/prim_id.h).
    const simd::Mask<Float> on_sphere = is_kind<SphereKind, Float>(scene.ids, hit.prim);
    const Int sphere_id = simd::select(on_sphere && active, index_in_kind<SphereKind, Float>(scene.ids, hit.prim), Int(0));
    // Planes: ids after every bounded kind (outside the BVH); a scene without them pays a branch.
    simd::Mask<Float> on_plane(false);
    if (scene.ids.planes() != 0) on_plane = active && is_plane<Float>(scene.ids, hit.prim);
    const simd::Mask<Float> on_triangle = !on_sphere && !on_plane;
    const Int tri_id = simd::select(on_triangle && active, index_in_kind<TriangleKind, Float>(scene.ids, hit.prim), Int(0));
    V n = zero3;
    Int material(0);
    if (simd::any(on_sphere && active)) {
        const Spheres& s = *scene.spheres;
        n = sphere_normal(gather3<Float>(s.cx, s.cy, s.cz, sphere_id), p);
        material = simd::gather<Float>(scene.sphere_material.data(), sphere_id);
    }
    if (simd::any(on_triangle && active)) {
        const Triangles& t = *scene.triangles;
        n = select(on_sphere, n, gather3<Float>(t.nx, t.ny, t.nz, tri_id));
        material = simd::select(on_sphere, material, simd::gather<Float>(scene.triangle_material.data(), tri_id));
    }
    if (simd::any(on_plane)) {
        const Planes& pl = *scene.planes;
        const Int plane_id = simd::select(on_plane, hit.prim - Int(scene.ids.count()), Int(0));
        n = select(on_plane, gather3<Float>(pl.nx, pl.ny, pl.nz, plane_id), n);  // unit, from the loader
        material = simd::select(on_plane, simd::gather<Float>(scene.plane_material.data(), plane_id), material);
    }
    const MaterialTable& mt = scene.materials;
    const MaterialLanes<Float> fetch(material, active);
    const Int type = fetch(mt.type);
    const simd::Mask<Float> phong = active && simd::float_mask<Float>(type == Int(std::int32_t(MaterialType::phong)));
    const simd::Mask<Float> mirror = active && simd::float_mask<Float>(type == Int(std::int32_t(MaterialType::mirror)));
    const simd::Mask<Float> glass = active && !phong && !mirror;

    const Float d_dot_n = dot(d, n);
    const simd::Mask<Float> entering = d_dot_n < zero;
    const V n_f = select(entering, n, -n);  // faces the incoming ray
    Observer::surface(p, n, material, entering, weight, active);
    // Shading normal: the interpolated vertex normal on smooth mesh triangles, else n (bit for
    // bit); it shades and bends rays, the geometric n decides entering and the offsets.
    bool smooth_lanes = false;
    V n_s = n;
    if (scene.shading_normals != nullptr && !scene.shading_normals->empty() && simd::any(on_triangle && active)) {
        const TriangleShadingNormals& sn = *scene.shading_normals;
        const simd::Mask<Float> smooth =
            active && on_triangle && simd::float_mask<Float>(simd::gather<Float>(sn.smooth.data(), tri_id) != Int(0));
        if (simd::any(smooth)) {
            const Triangles& t = *scene.triangles;
            const Barycentric<Float> w = barycentric(gather3<Float>(t.ax, t.ay, t.az, tri_id),
                                                     gather3<Float>(t.bx, t.by, t.bz, tri_id),
                                                     gather3<Float>(t.cx, t.cy, t.cz, tri_id), p);
            simd::Mask<Float> valid;
            const V ns = interpolate_normal(gather3<Float>(sn.ax, sn.ay, sn.az, tri_id),
                                            gather3<Float>(sn.bx, sn.by, sn.bz, tri_id),
                                            gather3<Float>(sn.cx, sn.cy, sn.cz, tri_id), w, valid);
            n_s = shading_normal(n, ns, entering, d, smooth && valid);
            smooth_lanes = true;
        }
    }
    const V n_sf = select(entering, n_s, -n_s);  // the shading normal facing the incoming ray

    if (rs.shading == Shading::flat) {
        const V kd = textured(fetch, mt.kd_checker, p, fetch(mt.kd_r, mt.kd_g, mt.kd_b), phong);
        const V km = fetch(mt.km_r, mt.km_g, mt.km_b);
        add_term<Observer>(film, Term::flat, in.pixel, weight * select(phong, kd, select(mirror, km, V(one, one, one))),
                           active);
        return out;
    }

    const Float eps = surface_epsilon(p);
    const V above = p + n_f * eps;  // origin of rays leaving on the incoming side
    const V km = fetch(mt.km_r, mt.km_g, mt.km_b);
    if (simd::any(phong)) {
        const V ka = textured(fetch, mt.ka_checker, p, fetch(mt.ka_r, mt.ka_g, mt.ka_b), phong);
        add_term<Observer>(film, Term::ambient, in.pixel, weight * ka * V(rs.ambient), phong);
        const V kd = textured(fetch, mt.kd_checker, p, fetch(mt.kd_r, mt.kd_g, mt.kd_b), phong);
        const V ks = fetch(mt.ks_r, mt.ks_g, mt.ks_b);
        const Float shininess = fetch(mt.shininess);
        ShadowRay<Float> sr;
        sr.ray.org = above;
        sr.ray.t_min = zero;
        sr.pixel = in.pixel;
        // One light sample towards `position` (a point light, a spot, a point of an area light).
        const auto towards = [&](const V& position) {
            const V to_light = position - p;
            sr.t_max = length(to_light);
            sr.ray.dir = to_light / sr.t_max;
        };
        // Its Blinn-Phong term, shadow-tested or deposited, on the lanes in `lit`.
        const auto emit = [&](const Light& light, const V& intensity, simd::Mask<Float> lit) {
            lit = lit && phong && dot(n_f, sr.ray.dir) > zero;
            if (simd::none(lit)) return;
            sr.contribution = weight * blinn_phong(n_sf, sr.ray.dir, d, kd, ks, shininess, intensity);
            Observer::light(light, sr, n_sf, kd, intensity, lit);
            if (rs.shadows) {
                cast_shadow(sr, lit);
            } else {
                add_term<Observer>(film, Term::light, in.pixel, sr.contribution, lit);
            }
        };
        for (const Light& light : scene.lights) {
            switch (light.type) {
            case LightType::point: towards(V(light.position)); emit(light, V(light.intensity), phong); break;
            case LightType::directional:
                sr.t_max = Float(__builtin_inff());
                sr.ray.dir = -V(light.direction);
                emit(light, V(light.intensity), phong);
                break;
            case LightType::spot:
                towards(V(light.position));
                emit(light, V(light.intensity), phong && in_spot_cone(sr.ray.dir, light.direction, light.cos_angle));
                break;
            case LightType::area: {
                // SIMD: every lane takes the same n samples (a loop over the light, not over
                // lanes); each lane's jitter comes from its own hit point.
                const V intensity = V(light.intensity) / Float(float(light.samples));
                const simd::UInt<Float> key = hit_key(p);
                const auto index = std::uint32_t(&light - scene.lights.data());
                for (int k = 0; k < light.samples; ++k) {
                    towards(area_light_point<Float>(light.corner, light.edge_u, light.edge_v, light.strata, k, rs.seed,
                                             index, key));
                    emit(light, intensity, phong);
                }
                break;
            }
            }
        }
    }
    if (depth >= rs.max_depth) return out;

    // Mirror term (phong with km > 0, mirror) and the dielectric's reflected share.
    const simd::Mask<Float> dielectric = glass;
    V reflect_weight = select(dielectric, zero3, weight * km);
    if (simd::any(dielectric)) {
        const Float ior = fetch(mt.ior);
        const Float eta = simd::select(entering, one / ior, ior);
        V t_dir;
        simd::Mask<Float> refracts = dielectric && refract(d, n_sf, eta, t_dir);
        V n_o = n_s;  // the normal Snell and Schlick used, outward
        if (smooth_lanes) {
            // A shading normal may bend the refracted ray back out on the incoming side near a
            // silhouette: those lanes refract about the geometric normal instead.
            const simd::Mask<Float> back_out = dielectric && dot(t_dir, n_f) >= zero;
            if (simd::any(back_out)) {
                V t_geometric;
                const simd::Mask<Float> refracts_geometric = refract(d, n_f, eta, t_geometric);
                t_dir = select(back_out, t_geometric, t_dir);
                refracts = simd::select(back_out, dielectric && refracts_geometric, refracts);
                n_o = select(back_out, n, n_o);
            }
        }
        const Float cos_outside = simd::select(entering, -dot(d, n_o), dot(t_dir, n_o));
        const Float fresnel = simd::select(fetch(mt.schlick) > zero,
                                           schlick(cos_outside, ior),
                                           fetch(mt.reflectance));
        // Total internal reflection sends everything to the reflected ray.
        const Float r = simd::select(refracts, fresnel, one);
        Observer::dielectric(eta, cos_outside, fresnel, r, refracts, dielectric);
        reflect_weight = select(dielectric, weight * r, reflect_weight);

        PathRay<Float>& t = out.refract;
        t.ray.org = p - n_f * eps;
        t.ray.dir = t_dir;
        t.ray.t_min = zero;
        t.weight = weight * (one - r);
        // Entering: the ray now travels in this material; leaving: in vacuum.
        t.medium = select(entering, fetch(mt.att_r, mt.att_g, mt.att_b), zero3);
        t.pixel = in.pixel;
        const Float tw = max_component(t.weight);
        out.refract_active = refracts && tw >= Float(rs.min_weight) && tw > zero;
    }
    const Float rw = max_component(reflect_weight);
    out.reflect_active = active && rw >= Float(rs.min_weight) && rw > zero;
    // SIMD: most packets reflect nothing (matte hits: km = 0); their reflected ray is never read
    // (callers test reflect_active first), so it is not built. The reference builds it always.
    if (!reference && simd::none(out.reflect_active)) return out;
    PathRay<Float>& r = out.reflect;
    r.ray.org = above;
    r.ray.dir = reflect(d, n_sf);
    // A shading normal may send the reflected ray below the surface: reflect about n there.
    if (smooth_lanes) r.ray.dir = select(dot(r.ray.dir, n_f) <= zero, reflect(d, n_f), r.ray.dir);
    r.ray.t_min = zero;
    r.weight = reflect_weight;
    r.medium = in.medium;  // a reflected ray stays on the side it came from
    r.pixel = in.pixel;
    return out;
}

RT_ISA_END
}  // namespace rt
