// Fuzz target: the mesh (OBJ) loader, through its public entry: a scene whose one mesh object
// names a file holding the fuzz input. rt::Error is an expected refusal; anything else is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/error.h"
#include "fuzz_util.h"
#include "scene/load.h"

namespace {

// A minimal valid scene (docs/scene-format.md) around one mesh object; the transform is not
// the identity so the per-vertex transform runs on the parsed positions.
const char scene_text[] = R"({
  "camera": { "eye": [0, 0, 5], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_y": 40, "width": 8, "height": 8 },
  "render": { "samples": 1, "sampler": "jittered", "max_depth": 2, "background": [0, 0, 0],
              "ambient": [0.1, 0.1, 0.1], "shading": "blinn-phong" },
  "materials": { "m": { "type": "phong", "ka": [0.1, 0.1, 0.1], "kd": [0.5, 0.5, 0.5], "ks": [0, 0, 0],
                        "shininess": 1 } },
  "lights": [ { "type": "point", "position": [0, 4, 4], "intensity": [1, 1, 1] } ],
  "objects": [ { "type": "mesh", "file": "input.obj", "material": "m",
                 "scale": 0.5, "rotate_y": 30, "translate": [0, 0.1, 0] } ]
})";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    (void)rt::fuzz::write_scratch_file("input.obj", reinterpret_cast<const char*>(data), size);
    try {
        (void)rt::parse_scene(scene_text, rt::fuzz::scratch_dir() + "/scene.json");
    } catch (const rt::Error&) {
    }
    return 0;
}
