// Portable Float Map (greyscale "Pf") encoding and decoding.
#include "image/pfm.h"

#include <bit>
#include <cctype>
#include <cstring>

#include "core/error.h"

namespace rt {

std::vector<std::uint8_t> encode_pfm(const GreyImage& image) {
    static_assert(std::endian::native == std::endian::little, "PFM with scale -1 is little-endian");
    const std::string header = "Pf\n" + std::to_string(image.width) + " " + std::to_string(image.height) + "\n-1.0\n";
    std::vector<std::uint8_t> out(header.begin(), header.end());
    const std::size_t row = std::size_t(image.width) * sizeof(float);
    out.resize(header.size() + row * std::size_t(image.height));
    std::uint8_t* p = out.data() + header.size();
    for (int y = image.height - 1; y >= 0; --y, p += row)
        std::memcpy(p, image.values.data() + std::size_t(y) * std::size_t(image.width), row);
    return out;
}

GreyImage decode_pfm(const std::string& bytes, const std::string& name) {
    const auto fail = [&](const std::string& why) { return Error(name + ": not a greyscale PFM: " + why); };
    std::size_t at = 0;
    // The header: three whitespace-separated tokens after "Pf", one whitespace byte before the data.
    const auto token = [&]() {
        while (at < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[at]))) ++at;
        const std::size_t start = at;
        while (at < bytes.size() && !std::isspace(static_cast<unsigned char>(bytes[at]))) ++at;
        if (at == start || at - start > 32) throw fail("truncated header");
        return bytes.substr(start, at - start);
    };
    if (token() != "Pf") throw fail("magic is not 'Pf'");
    GreyImage image;
    try {
        image.width = std::stoi(token());
        image.height = std::stoi(token());
    } catch (const std::logic_error&) {
        throw fail("bad size");
    }
    double scale = 0;
    try {
        scale = std::stod(token());
    } catch (const std::logic_error&) {
        throw fail("bad scale");
    }
    if (image.width <= 0 || image.height <= 0 || image.width > 65536 || image.height > 65536 || scale == 0)
        throw fail("bad size or scale");
    ++at;  // the single whitespace byte that ends the header
    const std::size_t row = std::size_t(image.width) * sizeof(float);
    if (bytes.size() < at || bytes.size() - at != row * std::size_t(image.height))
        throw fail("expected " + std::to_string(row * std::size_t(image.height)) + " bytes of data");
    const bool swap = (scale > 0) == (std::endian::native == std::endian::little);
    image.values.resize(std::size_t(image.width) * std::size_t(image.height));
    for (int y = 0; y < image.height; ++y) {
        const char* src = bytes.data() + at + std::size_t(image.height - 1 - y) * row;
        for (int x = 0; x < image.width; ++x) {
            std::uint32_t u;
            std::memcpy(&u, src + std::size_t(x) * 4, 4);
            if (swap) u = __builtin_bswap32(u);
            std::memcpy(&image.values[std::size_t(y) * std::size_t(image.width) + std::size_t(x)], &u, 4);
        }
    }
    return image;
}

}  // namespace rt
