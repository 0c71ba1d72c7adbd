// The PNG writer (image/png.h) and the exact tonemap table (image/tonemap.cpp).
#include <catch2/catch.hpp>

#include <zlib.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "image/image.h"
#include "image/png.h"
#include "test_util.h"

namespace {

std::uint32_t be32(const std::uint8_t* p) {
    return std::uint32_t(p[0]) << 24 | std::uint32_t(p[1]) << 16 | std::uint32_t(p[2]) << 8 | p[3];
}

/// Decodes `png` independently of the writer: chunk CRCs, zlib (whose Adler-32 `uncompress`
/// checks) and the Sub filter undone by hand. Returns the RGB bytes.
std::vector<std::uint8_t> decode(const std::vector<std::uint8_t>& png, int& width, int& height) {
    REQUIRE(png.size() > 8);
    REQUIRE(std::vector<std::uint8_t>(png.begin(), png.begin() + 8) ==
            std::vector<std::uint8_t>{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'});
    std::vector<std::uint8_t> idat;
    std::size_t at = 8;
    bool ended = false;
    while (at + 12 <= png.size()) {
        const std::uint32_t size = be32(&png[at]);
        const std::string type(reinterpret_cast<const char*>(&png[at + 4]), 4);
        REQUIRE(at + 12 + size <= png.size());
        CHECK(be32(&png[at + 8 + size]) == crc32(0, &png[at + 4], uInt(size + 4)));
        const std::uint8_t* data = &png[at + 8];
        if (type == "IHDR") {
            REQUIRE(size == 13);
            width = int(be32(data));
            height = int(be32(data + 4));
            CHECK(data[8] == 8);   // bit depth
            CHECK(data[9] == 2);   // truecolour
            CHECK(data[12] == 0);  // no interlace
        } else if (type == "IDAT") {
            idat.insert(idat.end(), data, data + size);
        } else if (type == "IEND") {
            ended = true;
        }
        at += 12 + size;
    }
    CHECK(ended);
    CHECK(at == png.size());
    const std::size_t stride = std::size_t(width) * 3;
    std::vector<std::uint8_t> filtered(std::size_t(height) * (stride + 1));
    uLongf length = uLongf(filtered.size());
    REQUIRE(uncompress(filtered.data(), &length, idat.data(), uLong(idat.size())) == Z_OK);
    REQUIRE(length == filtered.size());
    std::vector<std::uint8_t> rgb(std::size_t(height) * stride);
    for (int y = 0; y < height; ++y) {
        const std::uint8_t* row = &filtered[std::size_t(y) * (stride + 1)];
        REQUIRE(row[0] == 1);  // Sub
        for (std::size_t i = 0; i < stride; ++i)
            rgb[std::size_t(y) * stride + i] =
                std::uint8_t(row[1 + i] + (i >= 3 ? rgb[std::size_t(y) * stride + i - 3] : 0));
    }
    return rgb;
}

}  // namespace

TEST_CASE("encode_png_rgb8 writes a valid PNG of the exact pixels, for one band and many", "[image][png]") {
    rt::test::Rng rng(20261217);
    // 1 row; exactly one 64-row band; a partial last band; several bands and an odd width;
    // bands cut by the width. (129 rows: four bands of 32, 32, 32 and 33 rows; 1500 x 50:
    // 65024 / 4501 = 14 rows a band at most, ceil(50 / 14) = 4 bands of 12 or 13 rows.)
    const std::vector<std::pair<int, int>> sizes = {{1, 1}, {5, 1}, {64, 64}, {3, 200}, {257, 129}, {1500, 50}};
    for (const auto& [w, h] : sizes) {
        std::vector<std::uint8_t> rgb(std::size_t(w) * h * 3);
        // Half noise, half smooth gradient: both the literal and the match paths of deflate.
        for (std::size_t i = 0; i < rgb.size(); ++i)
            rgb[i] = i % 2 ? std::uint8_t(rng.gen()) : std::uint8_t((i / 3) % 251);
        int dw = 0, dh = 0;
        const std::vector<std::uint8_t> png = rt::encode_png_rgb8(rgb.data(), w, h);
        INFO(w << "x" << h);
        CHECK(decode(png, dw, dh) == rgb);
        CHECK(dw == w);
        CHECK(dh == h);
        // The same pixels always give the same file.
        CHECK(rt::encode_png_rgb8(rgb.data(), w, h) == png);
    }
}

TEST_CASE("PNG bands: an even number of at most 64 rows, sized by the height for narrow images", "[image][png]") {
    // Worked by hand: up to 338 pixels wide (3 * 338 + 1 = 1015 bytes a row, 64 rows = 64960 <=
    // 65024) a band has 64 rows: ceil(h / 64) bands, one more if that is odd and above 1; band k
    // starts at floor(k * h / bands).
    CHECK(rt::png_bands(320, 1) == 1);
    CHECK(rt::png_bands(320, 64) == 1);
    CHECK(rt::png_bands(320, 65) == 2);  // rows 0, 32, 65: 32 + 33
    CHECK(rt::png_band_start(65, 2, 1) == 32);
    CHECK(rt::png_bands(320, 129) == 4);  // 3 -> 4: rows 0, 32, 64, 96, 129
    CHECK(rt::png_band_start(129, 4, 3) == 96);
    CHECK(rt::png_bands(320, 300) == 6);  // 5 -> 6 bands of 50 (before: four of 64 and one of 44)
    CHECK(rt::png_band_start(300, 6, 1) == 50);
    CHECK(rt::png_bands(320, 768) == 12);   // 12 bands of 64
    CHECK(rt::png_bands(338, 1080) == 18);  // 17 -> 18 bands of 60
    CHECK(rt::png_band_start(1080, 18, 17) == 1020);
    for (int h = 1; h <= 5000; ++h) {
        const int bands = rt::png_bands(200, h);
        INFO("height " << h);
        CHECK((bands == 1 || bands % 2 == 0));
        REQUIRE(rt::png_band_start(h, bands, 0) == 0);
        REQUIRE(rt::png_band_start(h, bands, bands) == h);
        for (int k = 0; k < bands; ++k) {
            const int rows = rt::png_band_start(h, bands, k + 1) - rt::png_band_start(h, bands, k);
            REQUIRE(rows >= 1);
            REQUIRE(rows <= 64);
        }
    }
}

TEST_CASE("PNG bands of wide images stay below the 65274 bytes where zlib slides its window", "[image][png]") {
    // Worked by hand: rows = floor(65024 / (3 * width + 1)), at least 1, at most 64.
    CHECK(rt::png_band_rows(1) == 64);
    CHECK(rt::png_band_rows(338) == 64);     // 65024 / 1015 = 64.06
    CHECK(rt::png_band_rows(339) == 63);     // 65024 / 1018 = 63.87
    CHECK(rt::png_band_rows(1024) == 21);    // 65024 / 3073 = 21.16: 64533 bytes a band
    CHECK(rt::png_band_rows(1920) == 11);    // 65024 / 5761 = 11.29
    CHECK(rt::png_band_rows(21674) == 1);    // 65023 bytes a row
    CHECK(rt::png_band_rows(21675) == 1);    // 65026 bytes: one row, even though it is larger
    CHECK(rt::png_band_rows(65536) == 1);
    // The small frame, 1024 x 768: ceil(768 / 21) = 37 -> 38 bands of 20 or 21 rows.
    CHECK(rt::png_bands(1024, 768) == 38);
    CHECK(rt::png_band_start(768, 38, 1) == 20);  // floor(768 / 38) = 20.2
    CHECK(rt::png_band_start(768, 38, 2) == 40);  // floor(1536 / 38) = 40.4
    // 1080p: ceil(1080 / 11) = 99 -> 100 bands of 10 or 11 rows.
    CHECK(rt::png_bands(1920, 1080) == 100);
    CHECK(rt::png_band_start(1080, 100, 1) == 10);
    for (int w = 1; w <= 21674; ++w) {
        const std::size_t row = std::size_t(w) * 3 + 1;
        const int rows = rt::png_band_rows(w);
        INFO("width " << w);
        REQUIRE(std::size_t(rows) * row <= 65024);                   // below the slide
        REQUIRE((rows == 64 || std::size_t(rows + 1) * row > 65024));  // as many rows as fit
        for (int h : {1, 767, 768, 1080}) {
            const int bands = rt::png_bands(w, h);
            for (int k = 0; k < bands; ++k)
                REQUIRE(rt::png_band_start(h, bands, k + 1) - rt::png_band_start(h, bands, k) <= rows);
        }
    }
}

TEST_CASE("write_image's PNG reads back through stb_image with the tonemapped bytes", "[image][png]") {
    const std::filesystem::path dir = std::filesystem::path(RT_TEST_TMP) / "png";
    std::filesystem::create_directories(dir);
    rt::Image image;
    image.width = 37;
    image.height = 70;
    for (int i = 0; i < image.width * image.height * 3; ++i) image.rgb.push_back(float(i % 300) / 256.f);
    const std::string path = (dir / "ramp.png").string();
    rt::write_image(path, image, rt::Tonemap::srgb);
    bool hdr = true;
    const rt::Image back = rt::read_image(path, &hdr);
    CHECK_FALSE(hdr);
    REQUIRE(back.rgb.size() == image.rgb.size());
    const std::vector<std::uint8_t> bytes = rt::to_8bit(image, rt::Tonemap::srgb);
    for (std::size_t i = 0; i < bytes.size(); ++i) REQUIRE(std::lround(back.rgb[i] * 255.f) == bytes[i]);
}

TEST_CASE("to_8bit's table equals the tonemap definition", "[image][tonemap]") {
    // Worked by hand: clamp 0.5 -> round(127.5) = 128; sRGB 0.5 -> 1.055 * 0.5^(1/2.4) - 0.055
    // = 0.735357 -> round(187.516) = 188; sRGB 0.002 (linear part) -> 12.92 * 0.002 * 255 = 6.59 -> 7.
    CHECK(rt::tonemap_byte(0.5f, rt::Tonemap::clamp) == 128);
    CHECK(rt::tonemap_byte(0.5f, rt::Tonemap::srgb) == 188);
    CHECK(rt::tonemap_byte(0.002f, rt::Tonemap::srgb) == 7);
    for (const rt::Tonemap t : {rt::Tonemap::clamp, rt::Tonemap::srgb}) {
        rt::Image image;
        const float inf = std::numeric_limits<float>::infinity();
        image.rgb = {0.f, -0.f, -1.f, 0.5f, 0.002f, 1.f, 1.0000001f, 7.f, inf, -inf,
                     std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::denorm_min(),
                     std::numeric_limits<float>::max()};
        // Every 509th float of [0, 1] (2.1 million of them): each threshold's neighbourhood is hit
        // on both sides. (The whole of [0, 1] was checked once, exhaustively: 1.07e9 floats per curve.)
        for (std::uint32_t bits = 0; bits <= 0x3f800000u; bits += 509) image.rgb.push_back(std::bit_cast<float>(bits));
        while (image.rgb.size() % 3) image.rgb.push_back(0.25f);
        image.width = int(image.rgb.size() / 3);
        image.height = 1;
        const std::vector<std::uint8_t> fast = rt::to_8bit(image, t);
        for (std::size_t i = 0; i < image.rgb.size(); ++i) {
            if (fast[i] == rt::tonemap_byte(image.rgb[i], t)) continue;
            FAIL("float bits " << std::bit_cast<std::uint32_t>(image.rgb[i]) << ": table " << int(fast[i])
                               << ", definition " << int(rt::tonemap_byte(image.rgb[i], t)));
        }
    }
}

TEST_CASE("adler32_update gives zlib's Adler-32 for every length and for the largest sums", "[image][png]") {
    // Worked by hand (RFC 1950): "abc" from 1: s1 = 1 + 97 + 98 + 99 = 295 = 0x127,
    // s2 = 98 + 196 + 295 = 589 = 0x24d. "Wikipedia": 0x11e60398 (the usual worked example).
    const std::string abc = "abc", wiki = "Wikipedia";
    CHECK(rt::adler32_update(1, reinterpret_cast<const std::uint8_t*>(abc.data()), abc.size()) == 0x024d0127u);
    CHECK(rt::adler32_update(1, reinterpret_cast<const std::uint8_t*>(wiki.data()), wiki.size()) == 0x11e60398u);
    CHECK(rt::adler32_update(1, nullptr, 0) == 1u);
    rt::test::Rng rng(20261222);
    std::vector<std::uint8_t> noise(70000);
    for (std::uint8_t& b : noise) b = std::uint8_t(rng.gen());
    // Every length across the 32-byte chunks and the 4 KiB blocks, from the start and from an offset.
    for (std::size_t n = 0; n <= 9000; ++n) {
        INFO("length " << n);
        REQUIRE(rt::adler32_update(1, noise.data(), n) == adler32(1, noise.data(), uInt(n)));
        REQUIRE(rt::adler32_update(1, noise.data() + 7, n) == adler32(1, noise.data() + 7, uInt(n)));
    }
    // All 0xff: the largest lane sums; a start near the modulus in both halves; in two pieces.
    const std::vector<std::uint8_t> ff(std::size_t(1) << 22, 0xff);
    for (std::size_t n : {std::size_t(4096), std::size_t(4097), std::size_t(65536), ff.size()}) {
        INFO("0xff x " << n);
        CHECK(rt::adler32_update(1, ff.data(), n) == adler32(1, ff.data(), uInt(n)));
        CHECK(rt::adler32_update(0xfff0fff0u, ff.data(), n) == adler32(0xfff0fff0u, ff.data(), uInt(n)));
    }
    const std::uint32_t first = rt::adler32_update(1, noise.data(), 33333);
    CHECK(rt::adler32_update(first, noise.data() + 33333, noise.size() - 33333) ==
          adler32(1, noise.data(), uInt(noise.size())));
}
