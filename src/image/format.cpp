// Image file formats: which writer or reader a path's extension selects.
#include "image/format.h"

#include <cctype>
#include <filesystem>

#include "core/error.h"
#include "image/exr.h"

namespace rt {

namespace {

constexpr const char* known_extensions = "known: .png, .ppm, .hdr, .exr";

std::string lower(std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

}  // namespace

ImageFormat image_format(const std::string& path) {
    const std::string ext = std::filesystem::path(path).extension().string();
    const std::string key = lower(ext);
    if (key == ".png") return ImageFormat::png;
    if (key == ".ppm") return ImageFormat::ppm;
    if (key == ".hdr") return ImageFormat::hdr;
    if (key == ".exr") {
        if (!exr_supported()) throw Error(path + ": " + exr_unavailable(), 2);
        return ImageFormat::exr;
    }
    if (ext.empty()) throw Error(path + ": no image extension (" + known_extensions + ")", 2);
    throw Error(path + ": unknown image extension '" + ext + "' (" + known_extensions + ")", 2);
}

}  // namespace rt
