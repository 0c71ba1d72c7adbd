// OpenEXR output: the encoder lives in the module raylanes_exr.so, opened on the first .exr (docs/design-notes.md, "Optional libraries as modules").
#include "image/exr.h"

#include <mutex>

#include "core/error.h"
#include "core/module.h"
#include "image/exr_module.h"

namespace rt {
namespace {

struct ExrModule {
    RtExrEncode encode = nullptr;
    std::string unavailable;  ///< why .exr cannot be written; empty when it can
};

/// Opened once per process, on first use.
const ExrModule& exr_module() {
    static const ExrModule module = [] {
        ExrModule m;
#ifdef RT_HAVE_OPENEXR
        std::string error;
        m.encode = reinterpret_cast<RtExrEncode>(module_symbol("raylanes_exr.so", rt_exr_encode_symbol, false, error));
        if (m.encode == nullptr) m.unavailable = "no OpenEXR support (.exr): its module could not be loaded: " + error;
#else
        m.unavailable = "this build of raylanes has no OpenEXR support (.exr)";
#endif
        return m;
    }();
    return module;
}

}  // namespace

bool exr_supported() { return exr_module().encode != nullptr; }

std::string exr_unavailable() { return exr_module().unavailable; }

std::vector<std::uint8_t> encode_exr(const Image& image) {
    const ExrModule& module = exr_module();
    if (module.encode == nullptr) return {};
    std::vector<std::uint8_t> bytes;
    std::string error;
    if (module.encode(image.rgb.data(), image.width, image.height, &bytes, &error) == 0)
        throw Error("cannot write: OpenEXR: " + error, 1);
    return bytes;
}

}  // namespace rt
