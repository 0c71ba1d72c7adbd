// Float3: three floats as stored in scenes; the math type is Vec3<Float> (core/vec3.h).
#pragma once

namespace rt {

/// Plain storage for a point, direction or RGB colour. No member functions on purpose:
/// data types live outside the per-ISA namespaces, math lives inside them.
struct Float3 {
    float x = 0.f, y = 0.f, z = 0.f;
};

}  // namespace rt
