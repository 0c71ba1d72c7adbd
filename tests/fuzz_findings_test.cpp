// The image readers' in-memory entry point (rt::decode_image, the image fuzz target's way in) and
// regression tests for what fuzzing found in the readers (docs/security.md, Fuzzing).
#include <catch2/catch.hpp>

#include <filesystem>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "image/image.h"

namespace {

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// The message of the rt::Error that decoding `bytes` throws ("" if none).
std::string decode_error(const std::string& bytes) {
    try {
        (void)rt::decode_image(bytes, "in-memory.img");
    } catch (const rt::Error& e) {
        CHECK(e.exit_code() == 2);
        return e.what();
    }
    return "";
}

}  // namespace

TEST_CASE("decode_image reads the same image as read_image, for each format of the fuzz seeds", "[image][fuzz]") {
    for (const char* name : {"rgb_2x2.png", "rgb_2x2.ppm", "comment_1x1.ppm", "flat_2x1.hdr", "rle_8x1.hdr"}) {
        INFO(name);
        const std::string path = std::string(RT_SOURCE_DIR) + "/fuzz/corpus/image/" + name;
        bool file_hdr = false, memory_hdr = true;
        const rt::Image from_file = rt::read_image(path, &file_hdr);
        const rt::Image from_memory = rt::decode_image(slurp(path), "x", &memory_hdr);
        CHECK(from_memory.width == from_file.width);
        CHECK(from_memory.height == from_file.height);
        CHECK(from_memory.rgb == from_file.rgb);
        CHECK(memory_hdr == file_hdr);
    }
}

TEST_CASE("decode_image decodes a P6 PPM's pixels as c/255, top row first", "[image][fuzz]") {
    const std::string ppm = std::string("P6\n2 1\n255\n") + char(255) + char(0) + char(51) + char(0) + char(102) + char(0);
    bool hdr = true;
    const rt::Image image = rt::decode_image(ppm, "two.ppm", &hdr);
    CHECK_FALSE(hdr);
    REQUIRE(image.width == 2);
    REQUIRE(image.height == 1);
    CHECK(image.rgb == rt::PixelVector{1.f, 0.f, 0.2f, 0.f, 0.4f, 0.f});
}

TEST_CASE("decode_image names the given file in its errors", "[image][fuzz]") {
    CHECK(decode_error("GIF89a") == "in-memory.img: not a PNG, PPM (P6) or Radiance HDR image");
    CHECK(decode_error("P6\n2 2\n255\n123") ==
          "in-memory.img: truncated PPM: 2x2 needs 12 bytes of pixels, found 3");
}

// Found by fuzzing: a header claiming far more pixels than the file holds made stb_image allocate
// the whole image (2 GB for this 57-byte HDR) and fill it for minutes before failing.
TEST_CASE("An HDR whose header claims more pixels than its bytes can encode is refused before decoding", "[image][fuzz]") {
    const std::string path = std::string(RT_SOURCE_DIR) + "/tests/data/fuzz_findings/hdr_claims_13000x13000.hdr";
    try {
        (void)rt::read_image(path);
        FAIL("no error");
    } catch (const rt::Error& e) {
        CHECK(e.exit_code() == 2);
        CHECK(std::string(e.what()) == path + ": malformed HDR: its header claims 13000x13000 pixels, more than its 57 bytes can hold");
    }
}

TEST_CASE("A PNG whose header claims more pixels than its bytes can encode is refused before decoding", "[image][fuzz]") {
    const std::string path = std::string(RT_SOURCE_DIR) + "/tests/data/fuzz_findings/png_claims_16000x16000.png";
    try {
        (void)rt::read_image(path);
        FAIL("no error");
    } catch (const rt::Error& e) {
        CHECK(e.exit_code() == 2);
        CHECK(std::string(e.what()) == path + ": malformed PNG: its header claims 16000x16000 pixels, more than its 69 bytes can hold");
    }
}

TEST_CASE("The pixel-count bound still reads well-compressed uniform PNG and HDR files", "[image][fuzz]") {
    // A uniform image is what compresses best (long deflate matches, maximal HDR runs).
    const std::filesystem::path folder = std::filesystem::path(RT_TEST_TMP) / "fuzz_findings_uniform";
    std::filesystem::remove_all(folder);
    std::filesystem::create_directories(folder);
    rt::Image image;
    image.width = 1500;
    image.height = 1000;
    image.rgb.assign(std::size_t(image.width) * std::size_t(image.height) * 3, 0.25f);
    for (const char* name : {"uniform.png", "uniform.hdr"}) {
        INFO(name);
        const std::string path = (folder / name).string();
        rt::write_image(path, image, rt::Tonemap::clamp);
        const rt::Image back = rt::read_image(path);
        CHECK(back.width == image.width);
        CHECK(back.height == image.height);
        REQUIRE(back.rgb.size() == image.rgb.size());
        CHECK(std::abs(back.rgb[0] - 0.25f) < 0.01f);
        CHECK(back.rgb.back() == back.rgb[0]);
    }
}

// Found by fuzzing: stb_image loops forever on a run-length HDR scanline cut short (it reads zeros
// past the end, and a zero count makes no progress); 49 bytes hung `raylanes diff`.
TEST_CASE("An HDR whose run-length scanlines end early is refused instead of hanging", "[image][fuzz]") {
    // The second file's header ends, as stb_image reads it, at a line of NUL bytes, not an empty line.
    for (const char* name : {"hdr_truncated_rle_scanline.hdr", "hdr_nul_header_line_truncated.hdr"}) {
        const std::string path = std::string(RT_SOURCE_DIR) + "/tests/data/fuzz_findings/" + name;
        try {
            (void)rt::read_image(path);
            FAIL("no error");
        } catch (const rt::Error& e) {
            CHECK(e.exit_code() == 2);
            CHECK(std::string(e.what()) == path + ": malformed HDR: its run-length scanlines end early");
        }
    }
}

// Found by fuzzing: stb_image sized its compressed-data buffer from a chunk length the 75-byte
// file did not hold, allocating about 2 GB before it noticed.
TEST_CASE("A PNG with a chunk running past the end of the file is refused before decoding", "[image][fuzz]") {
    const std::string path = std::string(RT_SOURCE_DIR) + "/tests/data/fuzz_findings/png_chunk_past_end.png";
    try {
        (void)rt::read_image(path);
        FAIL("no error");
    } catch (const rt::Error& e) {
        CHECK(e.exit_code() == 2);
        CHECK(std::string(e.what()) == path + ": malformed PNG: a chunk runs past the end of the file");
    }
}
