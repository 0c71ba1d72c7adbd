// Fuzz target: rt::parse_scene on arbitrary scene text. rt::Error is the expected way to refuse
// input; any other exception, a crash, a sanitizer report or a timeout is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/error.h"
#include "fuzz_util.h"
#include "scene/load.h"

namespace {

/// The scene's path: relative mesh paths resolve into the scratch folder, which holds one
/// valid mesh, m.obj (the dictionary offers "m.obj"), so mesh objects can parse all the way.
const std::string& scene_path() {
    static const std::string path = [] {
        const char mesh[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n";
        (void)rt::fuzz::write_scratch_file("m.obj", mesh, sizeof mesh - 1);
        return rt::fuzz::scratch_dir() + "/fuzz.json";
    }();
    return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    try {
        (void)rt::parse_scene(text, scene_path());
    } catch (const rt::Error&) {
    }
    return 0;
}
