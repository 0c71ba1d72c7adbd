// The registration list of primitive kinds: the one place bvh/ and render/ learn which kinds exist.
#pragma once

#include <tuple>
#include <type_traits>

#include "geometry/planes.h"
#include "geometry/spheres.h"
#include "geometry/triangles.h"

namespace rt {

/// A list of primitive kinds, each a traits struct (SphereKind in geometry/spheres.h is one).
template <class... Kinds>
struct KindList {
    static constexpr int count = sizeof...(Kinds);
    /// std::tuple<F<K>...> over the kinds, in list order.
    template <template <class> class F>
    using Each = std::tuple<F<Kinds>...>;
    /// The position of `K` in the list.
    template <class K>
    static constexpr int index_of = [] {
        int i = 0, found = -1;
        ((std::is_same_v<K, Kinds> ? found = i++ : i++), ...);
        return found;
    }();
    /// f(K{}) for each kind K, in list order. Forced inline, as every loop over the kinds is:
    /// they sit in hot loops, whose registers a call would spill.
    template <class F>
    [[gnu::always_inline]] static constexpr void for_each(F&& f) {
        (f(Kinds{}), ...);
    }
    /// f(K{}) for each kind K, last kind first.
    template <class F>
    [[gnu::always_inline]] static constexpr void for_each_reversed(F&& f) {
        reversed<Kinds...>(f);
    }

private:
    template <class First, class... Rest, class F>
    [[gnu::always_inline]] static constexpr void reversed(F& f) {
        if constexpr (sizeof...(Rest) > 0) reversed<Rest...>(f);
        f(First{});
    }
};

/// Every primitive kind, in id order: the ids of a kind follow those of all kinds before it
/// (geometry/prim_id.h), so the tie rule "equal distance: lower id" prefers earlier kinds.
/// docs/design-notes.md, "Adding a primitive kind", says what else a new kind provides.
using PrimitiveKinds = KindList<SphereKind, TriangleKind>;

inline constexpr int kind_count = PrimitiveKinds::count;

/// The unbounded kinds: no box, so in no BVH leaf; every query tests them beside the traversal
/// (render/intersect.h), and their ids follow those of every kind of PrimitiveKinds
/// (geometry/prim_id.h), so at equal distance a bounded primitive wins. A PrimId of kind
/// kind_count + j is of the j-th unbounded kind.
using UnboundedKinds = KindList<PlaneKind>;

/// The position of kind `K` in PrimitiveKinds.
template <class K>
inline constexpr int kind_ordinal = PrimitiveKinds::index_of<K>;

template <class F>
[[gnu::always_inline]] constexpr void for_each_kind(F&& f) {
    PrimitiveKinds::for_each(f);
}
template <class F>
[[gnu::always_inline]] constexpr void for_each_kind_reversed(F&& f) {
    PrimitiveKinds::for_each_reversed(f);
}

template <class K>
using ArraysOf = const typename K::Arrays*;

/// The primitives of a scene: one set of SoA arrays per kind (Scene::primitives() makes one).
using PrimitiveSet = PrimitiveKinds::Each<ArraysOf>;

/// The arrays of kind `K` in `set`.
template <class K>
[[nodiscard]] const typename K::Arrays& arrays_of(const PrimitiveSet& set) {
    return *std::get<kind_ordinal<K>>(set);
}

}  // namespace rt
