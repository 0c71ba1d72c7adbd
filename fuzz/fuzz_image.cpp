// Fuzz target: the image readers behind `raylanes diff` (PNG, PPM P6, Radiance HDR) on arbitrary
// bytes, then a diff of the image with itself. rt::Error is an expected refusal; anything else
// is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/error.h"
#include "image/image.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string bytes(reinterpret_cast<const char*>(data), size);
    try {
        bool hdr = false;
        const rt::Image image = rt::decode_image(bytes, "fuzz-input", &hdr);
        (void)rt::diff_images(image, image, hdr);
    } catch (const rt::Error&) {
    }
    return 0;
}
