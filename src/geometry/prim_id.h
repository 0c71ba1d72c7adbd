// Primitive ids: one int32 per primitive of any kind, and the (kind, index) it stands for.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "geometry/kinds.h"
#include "simd/lanes.h"

namespace rt {

/// A primitive: its kind (the position in PrimitiveKinds) and its index among that kind.
struct PrimId {
    int kind = 0;
    std::int32_t index = 0;
    friend bool operator==(const PrimId&, const PrimId&) = default;

    /// The kind's name in the singular ("sphere", "triangle").
    [[nodiscard]] const char* kind_name() const {
        const char* name = "?";
        int k = 0;
        for_each_kind([&](auto kind) {
            if (k++ == this->kind) name = decltype(kind)::name;
        });
        UnboundedKinds::for_each([&](auto kind) {
            if (k++ == this->kind) name = decltype(kind)::name;
        });
        return name;
    }
};

/// The id space of one scene: primitive i of kind k has id first(k) + i, kinds in the order
/// of PrimitiveKinds, so ids run densely from 0 and sort by kind, then index (sphere i is i,
/// triangle j is the sphere count + j). Hits store ids; the tie rule prefers the lower id
/// (core/ray.h). Planes (the unbounded kind, outside the BVH) come last: plane i has id
/// count() + i. Only geometry/ turns ids into kinds and indices.
class PrimIds {
public:
    PrimIds() = default;
    explicit PrimIds(const PrimitiveSet& set, std::size_t planes = 0) : planes_(std::int32_t(planes)) {
        int k = 0;
        for_each_kind([&](auto kind) {
            using K = decltype(kind);
            first_[std::size_t(k + 1)] = first_[std::size_t(k)] + std::int32_t(K::size(arrays_of<K>(set)));
            ++k;
        });
    }

    /// The id of primitive `index` of kind `K`.
    template <class K>
    [[nodiscard]] std::int32_t encode(std::size_t index) const {
        return first_[kind_ordinal<K>] + std::int32_t(index);
    }
    /// The kind and index of `id`, which must be in [0, count()).
    /// (Ids from count() on are planes: kind kind_count.)
    [[nodiscard]] PrimId decode(std::int32_t id) const {
        if (id >= count()) return {kind_count, id - count()};
        int k = 0;
        while (k + 1 < kind_count && id >= first_[std::size_t(k + 1)]) ++k;
        return {k, id - first_[std::size_t(k)]};
    }
    /// The first id of kind `k` (for k == kind_count: count()).
    [[nodiscard]] std::int32_t first(int k) const { return first_[std::size_t(k)]; }
    /// Primitives of every bounded kind together (those in the BVH); the first plane's id.
    [[nodiscard]] std::int32_t count() const { return first_[kind_count]; }
    /// Planes: ids count() .. count() + planes() - 1.
    [[nodiscard]] std::int32_t planes() const { return planes_; }

private:
    std::array<std::int32_t, kind_count + 1> first_{};
    std::int32_t planes_ = 0;
};

RT_ISA_BEGIN

/// Lanes whose id is of kind `K`. Meaningful for ids of primitives only (not no_hit); the
/// first kind's test is one compare, as is the last's.
template <class K, class Float>
[[nodiscard]] inline simd::Mask<Float> is_kind(const PrimIds& ids, const simd::Int<Float>& id) {
    using Int = simd::Int<Float>;
    constexpr int k = kind_ordinal<K>;
    if constexpr (k == 0) {
        return simd::float_mask<Float>(id < Int(ids.first(1)));
    } else if constexpr (k + 1 == kind_count) {
        return simd::float_mask<Float>(id >= Int(ids.first(k)));
    } else {
        return simd::float_mask<Float>(id >= Int(ids.first(k))) && simd::float_mask<Float>(id < Int(ids.first(k + 1)));
    }
}

/// Lanes whose id is a plane's (ids from count() on; no_hit is -1, so never a plane).
template <class Float>
[[nodiscard]] inline simd::Mask<Float> is_plane(const PrimIds& ids, const simd::Int<Float>& id) {
    return simd::float_mask<Float>(id >= simd::Int<Float>(ids.count()));
}

/// The index among kind `K` of each lane's id (meaningful in lanes where is_kind<K> holds).
template <class K, class Float>
[[nodiscard]] inline simd::Int<Float> index_in_kind(const PrimIds& ids, const simd::Int<Float>& id) {
    if constexpr (kind_ordinal<K> == 0) return id;  // the first kind's ids start at 0
    else return id - simd::Int<Float>(ids.first(kind_ordinal<K>));
}

RT_ISA_END
}  // namespace rt
