// Boxes and bounds of a scene's primitives of every kind, in id order.
#include "geometry/primitives.h"

#include <algorithm>

namespace rt {

void primitive_boxes(const PrimitiveSet& set, const PrimIds& ids, std::size_t begin, std::size_t end, Box3* out) {
    for_each_kind([&](auto kind) {
        using K = decltype(kind);
        const auto& arrays = arrays_of<K>(set);
        const auto first = std::size_t(ids.first(kind_ordinal<K>));
        const std::size_t lo = std::max(begin, first), hi = std::min(end, first + K::size(arrays));
        for (std::size_t id = lo; id < hi; ++id) out[id - begin] = K::box(arrays, id - first);
    });
}

Box3 primitive_bounds(const PrimitiveSet& set) {
    Box3 b;
    for_each_kind([&](auto kind) {
        using K = decltype(kind);
        const auto& arrays = arrays_of<K>(set);
        for (std::size_t i = 0; i < K::size(arrays); ++i) b.grow(K::box(arrays, i));
    });
    return b;
}

}  // namespace rt
