// Boxes and bounds of a scene's primitives of every kind, in id order.
#pragma once

#include <cstddef>

#include "geometry/box.h"
#include "geometry/kinds.h"
#include "geometry/prim_id.h"

namespace rt {

/// Writes the boxes of the primitives with ids [begin, end) to out[0 .. end - begin).
void primitive_boxes(const PrimitiveSet& set, const PrimIds& ids, std::size_t begin, std::size_t end, Box3* out);

/// The union of every primitive's box (empty for no primitives): the scene's bounds.
[[nodiscard]] Box3 primitive_bounds(const PrimitiveSet& set);

}  // namespace rt
