// Image writers: PNG (image/png.h), binary PPM (P6), Radiance HDR (RGBE) and OpenEXR (image/exr.h), written through an OutputSet (image/atomic_file.h).
#include <stb_image_write.h>

#include <algorithm>
#include <cmath>
#include <span>
#include <string>

#include "core/error.h"
#include "image/atomic_file.h"
#include "image/exr.h"
#include "image/format.h"
#include "image/image.h"
#include "image/png.h"

namespace rt {

namespace {

using Bytes = std::vector<std::uint8_t>;

/// stb_image_write's output callback: appends to the Bytes behind `context`.
void append_bytes(void* context, void* data, int size) {
    auto* out = static_cast<Bytes*>(context);
    const auto* first = static_cast<const std::uint8_t*>(data);
    out->insert(out->end(), first, first + size);
}

/// The rows are tonemapped band by band inside the encoder's threads (image/png.h).
Bytes encode_png(const Image& image, Tonemap tonemap) {
    const std::size_t stride = std::size_t(image.width) * 3;
    return encode_png_rows(image.width, image.height, [&image, stride, tonemap](int row0, int rows, std::uint8_t* out) {
        to_8bit(image.rgb.data() + std::size_t(row0) * stride, std::size_t(rows) * stride, tonemap, out);
    });
}

std::string ppm_header(int width, int height) {
    return "P6\n" + std::to_string(width) + " " + std::to_string(height) + "\n255\n";
}

Bytes encode_ppm(const Image& image, Tonemap tonemap) {
    const std::string header = ppm_header(image.width, image.height);
    Bytes out(header.size() + image.rgb.size());
    std::copy(header.begin(), header.end(), out.begin());
    to_8bit(image.rgb.data(), image.rgb.size(), tonemap, out.data() + header.size());
    return out;
}

/// RGBE stores non-negative finite values below 2^127 only: NaN and negatives become 0,
/// larger values (and +inf) the largest representable. The tonemap does not apply: HDR is linear.
Bytes encode_hdr(const Image& image) {
    std::vector<float> linear(image.rgb.size());
    std::transform(image.rgb.begin(), image.rgb.end(), linear.begin(), [](float c) {
        return std::isnan(c) ? 0.f : std::clamp(c, 0.f, 1e38f);
    });
    Bytes out;
    if (stbi_write_hdr_to_func(append_bytes, &out, image.width, image.height, 3, linear.data()) == 0)
        out.clear();
    return out;
}

/// Throws rt::Error(1) when `image` has no pixels or its buffer does not match its size.
void check_image(const std::string& path, const Image& image) {
    const std::string size = std::to_string(image.width) + "x" + std::to_string(image.height);
    if (image.width <= 0 || image.height <= 0)
        throw Error(path + ": cannot write: the image is empty (" + size + ")", 1);
    const std::size_t expected = std::size_t(image.width) * std::size_t(image.height) * 3;
    if (image.rgb.size() != expected)
        throw Error(path + ": cannot write: a " + size + " image needs " + std::to_string(expected) +
                        " values, got " + std::to_string(image.rgb.size()),
                    1);
}

}  // namespace

std::vector<std::uint8_t> encode_image(const std::string& path, const Image& image, Tonemap tonemap) {
    const ImageFormat format = image_format(path);
    check_image(path, image);
    Bytes bytes;
    switch (format) {
        case ImageFormat::png: bytes = encode_png(image, tonemap); break;
        case ImageFormat::ppm: bytes = encode_ppm(image, tonemap); break;
        case ImageFormat::hdr: bytes = encode_hdr(image); break;
        case ImageFormat::exr: bytes = encode_exr(image); break;
    }
    if (bytes.empty()) throw Error(path + ": cannot write: encoding failed", 1);
    return bytes;
}

bool is_8bit_format(const std::string& path) {
    const ImageFormat format = image_format(path);
    return format == ImageFormat::png || format == ImageFormat::ppm;
}

void stage_image_rgb8(OutputSet& outputs, const std::string& path, int width, int height, const std::uint8_t* rgb8,
                      int threads) {
    const ImageFormat format = image_format(path);
    if (format != ImageFormat::png && format != ImageFormat::ppm)
        throw Error(path + ": cannot write 8-bit pixels as " + path.substr(path.rfind('.') + 1) + " (only .png, .ppm)", 2);
    if (width <= 0 || height <= 0 || rgb8 == nullptr)
        throw Error(path + ": cannot write: the image is empty (" + std::to_string(width) + "x" + std::to_string(height) + ")", 1);
    const std::span<const std::uint8_t> pixels(rgb8, std::size_t(width) * std::size_t(height) * 3);
    if (format == ImageFormat::png) {
        const Bytes bytes = encode_png_rgb8(rgb8, width, height, threads);
        if (bytes.empty()) throw Error(path + ": cannot write: encoding failed", 1);
        outputs.stage(path, bytes);
        return;
    }
    StagedFile& file = outputs.add(path);
    file.write(ppm_header(width, height));
    file.write(pixels);
    file.finish();
}

void write_image(const std::string& path, const Image& image, Tonemap tonemap) {
    write_file_atomically(path, encode_image(path, image, tonemap));
}

void check_output_path(const std::string& path) {
    (void)image_format(path);
    check_destination(path);
}

}  // namespace rt
