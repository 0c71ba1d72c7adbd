// Images: tonemapping known answers, PNG/PPM/HDR round trips, atomic writes, diff and PSNR.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/error.h"
#include "image/image.h"
#include "test_util.h"

namespace fs = std::filesystem;

namespace {

using rt::test::scratch_dir;

constexpr float nan_value = std::numeric_limits<float>::quiet_NaN();
constexpr float inf_value = std::numeric_limits<float>::infinity();

std::string file_text(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_text(const fs::path& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
}

/// Names in `folder`, to show that a failed write left nothing behind (no temporary files).
std::vector<std::string> entries(const fs::path& folder) {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(folder)) names.push_back(entry.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

/// The rt::Error thrown by `f`, if any.
template <class F>
std::optional<rt::Error> error_of(F&& f) {
    try {
        f();
    } catch (const rt::Error& e) {
        return e;
    }
    return std::nullopt;
}

rt::Image filled(int width, int height, float value) {
    rt::Image image;
    image.width = width;
    image.height = height;
    image.rgb.assign(std::size_t(width) * std::size_t(height) * 3, value);
    return image;
}

/// A 5x3 image whose channels are k/255 for k spread over 0..255, with out-of-range and NaN
/// values in the last pixel.
rt::Image ldr_pattern() {
    rt::Image image = filled(5, 3, 0.f);
    for (std::size_t i = 0; i < image.rgb.size(); ++i)
        image.rgb[i] = static_cast<float>((i * 37 + 11) % 256) / 255.f;
    const std::size_t last = image.rgb.size() - 3;
    image.rgb[last] = -0.5f;
    image.rgb[last + 1] = 7.f;
    image.rgb[last + 2] = nan_value;
    return image;
}

std::vector<int> bytes_of(const rt::Image& image, rt::Tonemap tonemap) {
    const std::vector<std::uint8_t> bytes = rt::to_8bit(image, tonemap);
    return {bytes.begin(), bytes.end()};
}

rt::Image one_pixel(float r, float g, float b) {
    rt::Image image = filled(1, 1, 0.f);
    image.rgb = {r, g, b};
    return image;
}

}  // namespace

TEST_CASE("to_8bit clamps and rounds: round(255 * clamp(c, 0, 1)), NaN as 0", "[image]") {
    const rt::Image image = [] {
        rt::Image im = filled(4, 1, 0.f);
        // 0.5 * 255 = 127.5 rounds up; 0.2f * 255 = 51.00000076; 1/255 stays 1.
        im.rgb = {0.f, 1.f, 0.5f, 0.2f, 1.f / 255.f, -0.25f, 1.5f, nan_value, inf_value, -inf_value, 0.998f, 0.001f};
        return im;
    }();
    // 0.998 * 255 = 254.49 -> 254; 0.001 * 255 = 0.255 -> 0.
    CHECK(bytes_of(image, rt::Tonemap::clamp) == std::vector<int>{0, 255, 128, 51, 1, 0, 255, 0, 255, 0, 254, 0});
}

TEST_CASE("to_8bit srgb applies the sRGB curve to the clamped value", "[image]") {
    // By hand: 0.5^(1/2.4) = 2^-0.41667 = 0.749154; 1.055 * 0.749154 - 0.055 = 0.735357; x255 = 187.52 -> 188.
    // 0.2^(1/2.4) = 0.511380; 1.055 * 0.511380 - 0.055 = 0.484529; x255 = 123.55 -> 124.
    // Linear segment: 0.002 * 12.92 = 0.02584; x255 = 6.589 -> 7. At the knee 0.0031308 * 12.92 = 0.04045 -> 10.31 -> 10.
    const rt::Image image = [] {
        rt::Image im = filled(3, 1, 0.f);
        im.rgb = {0.f, 1.f, 0.5f, 0.2f, 0.002f, 0.0031308f, -1.f, 2.f, nan_value};
        return im;
    }();
    CHECK(bytes_of(image, rt::Tonemap::srgb) == std::vector<int>{0, 255, 188, 124, 7, 10, 0, 255, 0});
}

TEST_CASE("PNG round trip is exact in 8 bits", "[image]") {
    const fs::path folder = scratch_dir("image_test_png");
    const rt::Image image = ldr_pattern();
    const std::string path = (folder / "image_test_round.png").string();
    rt::write_image(path, image, rt::Tonemap::clamp);

    bool is_hdr = true;
    const rt::Image back = rt::read_image(path, &is_hdr);
    CHECK_FALSE(is_hdr);
    REQUIRE(back.width == 5);
    REQUIRE(back.height == 3);
    CHECK(bytes_of(back, rt::Tonemap::clamp) == bytes_of(image, rt::Tonemap::clamp));
    for (std::size_t i = 0; i + 3 < image.rgb.size(); ++i) CHECK(back.rgb[i] == image.rgb[i]);  // c/255 exactly
    CHECK(file_text(path).substr(0, 8) == "\x89PNG\r\n\x1a\n");

    SECTION("srgb is applied before writing") {
        rt::write_image(path, image, rt::Tonemap::srgb);
        CHECK(bytes_of(rt::read_image(path), rt::Tonemap::clamp) == bytes_of(image, rt::Tonemap::srgb));
    }
    SECTION("the extension is case-insensitive") {
        const std::string upper = (folder / "image_test_upper.PNG").string();
        rt::write_image(upper, image, rt::Tonemap::clamp);
        CHECK(bytes_of(rt::read_image(upper), rt::Tonemap::clamp) == bytes_of(image, rt::Tonemap::clamp));
    }
}

TEST_CASE("PPM round trip is exact in 8 bits", "[image]") {
    const fs::path folder = scratch_dir("image_test_ppm");
    const rt::Image image = ldr_pattern();
    const std::string path = (folder / "image_test_round.ppm").string();
    rt::write_image(path, image, rt::Tonemap::clamp);

    const std::string text = file_text(path);
    const std::string header = "P6\n5 3\n255\n";
    CHECK(text.substr(0, header.size()) == header);
    CHECK(text.size() == header.size() + 5 * 3 * 3);

    bool is_hdr = true;
    const rt::Image back = rt::read_image(path, &is_hdr);
    CHECK_FALSE(is_hdr);
    REQUIRE(back.width == 5);
    REQUIRE(back.height == 3);
    CHECK(bytes_of(back, rt::Tonemap::clamp) == bytes_of(image, rt::Tonemap::clamp));
    for (std::size_t i = 0; i + 3 < image.rgb.size(); ++i) CHECK(back.rgb[i] == image.rgb[i]);
}

TEST_CASE("PPM headers may carry comments", "[image]") {
    const fs::path folder = scratch_dir("image_test_ppm_comments");
    const fs::path path = folder / "image_test_comments.ppm";
    write_text(path, std::string("P6\n# made by hand\n2 # width\n1\n# maxval next\n255\n") +
                         std::string("\x00\x80\xff\x01\x02\x03", 6));
    const rt::Image image = rt::read_image(path.string());
    REQUIRE(image.width == 2);
    REQUIRE(image.height == 1);
    CHECK(bytes_of(image, rt::Tonemap::clamp) == std::vector<int>{0, 128, 255, 1, 2, 3});
}

TEST_CASE("HDR round trip is linear, within RGBE precision", "[image]") {
    const fs::path folder = scratch_dir("image_test_hdr");
    rt::Image image = filled(4, 2, 0.f);
    image.rgb = {0.f,  0.f,   0.f,    1.f,   0.5f, 0.25f, 3.75f, 1000.f, 0.001f, 0.3f, 0.6f, 0.9f,
                 12.5f, 1e-4f, 7e-3f, 2.f,   2.f,  2.f,   0.1f,  0.2f,   0.3f,   -1.f, nan_value, 0.5f};
    const std::string path = (folder / "image_test_round.hdr").string();
    rt::write_image(path, image, rt::Tonemap::srgb);  // the tonemap does not apply to HDR

    bool is_hdr = false;
    const rt::Image back = rt::read_image(path, &is_hdr);
    CHECK(is_hdr);
    REQUIRE(back.width == 4);
    REQUIRE(back.height == 2);
    CHECK(file_text(path).substr(0, 2) == "#?");
    // RGBE keeps 8 mantissa bits shared by the pixel's largest channel m: truncation loses < m/128.
    for (std::size_t p = 0; p + 3 < image.rgb.size(); p += 3) {
        const float m = std::max({image.rgb[p], image.rgb[p + 1], image.rgb[p + 2]});
        for (std::size_t i = p; i < p + 3; ++i) {
            INFO("channel " << i << ": wrote " << image.rgb[i] << ", read " << back.rgb[i]);
            CHECK(back.rgb[i] <= image.rgb[i]);
            if (m > 0) CHECK(image.rgb[i] - back.rgb[i] < m / 128.f);
        }
    }
    CHECK(back.rgb[0] == 0.f);
    CHECK(back.rgb[3] == 1.f);   // powers of two are exact
    CHECK(back.rgb[4] == 0.5f);
    // Negative and NaN are stored as 0.
    CHECK(back.rgb[21] == 0.f);
    CHECK(back.rgb[22] == 0.f);
    CHECK(back.rgb[23] == 0.5f);
}

TEST_CASE("unknown extensions are bad usage, listing the known ones", "[image]") {
    const fs::path folder = scratch_dir("image_test_extension");
    const std::string path = (folder / "image_test_x.jpg").string();
    for (const auto& attempt : {std::function<void()>([&] { rt::write_image(path, filled(1, 1, 0.f), rt::Tonemap::clamp); }),
                                std::function<void()>([&] { rt::check_output_path(path); })}) {
        const auto error = error_of(attempt);
        REQUIRE(error);
        CHECK(error->exit_code() == 2);
        CHECK_THAT(error->what(), Catch::StartsWith(path + ": ") && Catch::Contains(".jpg") &&
                                      Catch::Contains(".png") && Catch::Contains(".ppm") && Catch::Contains(".hdr"));
    }
    const auto no_extension = error_of([&] { rt::check_output_path((folder / "image_test_x").string()); });
    REQUIRE(no_extension);
    CHECK(no_extension->exit_code() == 2);
    CHECK(entries(folder).empty());
}

TEST_CASE("writing into a missing folder throws and creates nothing", "[image]") {
    const fs::path folder = scratch_dir("image_test_missing");
    const std::string path = (folder / "no_such_folder" / "image_test_x.png").string();
    const auto error = error_of([&] { rt::write_image(path, filled(2, 2, 0.5f), rt::Tonemap::clamp); });
    REQUIRE(error);
    CHECK(error->exit_code() == 1);
    CHECK(std::string(error->what()) == path + ": cannot write: No such file or directory");
    CHECK(entries(folder).empty());

    const auto checked = error_of([&] { rt::check_output_path(path); });
    REQUIRE(checked);
    CHECK(checked->exit_code() == 1);
    CHECK(std::string(checked->what()) == path + ": cannot write: No such file or directory");
}

TEST_CASE("a failed write leaves an existing file byte-identical", "[image]") {
    const fs::path folder = scratch_dir("image_test_atomic");
    const std::string old_bytes = "not an image, and it must survive\n";
    const rt::Image image = filled(3, 2, 0.25f);

    SECTION("the target's parent is a regular file") {
        const fs::path blocker = folder / "image_test_blocker.png";
        write_text(blocker, old_bytes);
        const std::string path = (blocker / "image_test_x.png").string();
        const auto error = error_of([&] { rt::write_image(path, image, rt::Tonemap::clamp); });
        REQUIRE(error);
        CHECK(error->exit_code() == 1);
        CHECK(std::string(error->what()) == path + ": cannot write: Not a directory");
        const auto checked = error_of([&] { rt::check_output_path(path); });
        REQUIRE(checked);
        CHECK(checked->exit_code() == 1);
        CHECK(file_text(blocker) == old_bytes);
        CHECK(entries(folder) == std::vector<std::string>{"image_test_blocker.png"});
    }
    SECTION("the extension is unknown") {
        const fs::path target = folder / "image_test_keep.jpg";
        write_text(target, old_bytes);
        const auto error = error_of([&] { rt::write_image(target.string(), image, rt::Tonemap::clamp); });
        REQUIRE(error);
        CHECK(error->exit_code() == 2);
        CHECK(file_text(target) == old_bytes);
        CHECK(entries(folder) == std::vector<std::string>{"image_test_keep.jpg"});
    }
    SECTION("the rename fails after the temporary file was written") {
        // The target is a non-empty folder: rename(2) refuses, the temporary file must go.
        const fs::path target = folder / "image_test_dir.ppm";
        fs::create_directories(target);
        write_text(target / "image_test_inside.txt", old_bytes);
        const auto error = error_of([&] { rt::write_image(target.string(), image, rt::Tonemap::clamp); });
        REQUIRE(error);
        CHECK(error->exit_code() == 1);
        CHECK_THAT(error->what(), Catch::StartsWith(target.string() + ": cannot write: "));
        CHECK(file_text(target / "image_test_inside.txt") == old_bytes);
        CHECK(entries(folder) == std::vector<std::string>{"image_test_dir.ppm"});
        const auto checked = error_of([&] { rt::check_output_path(target.string()); });
        REQUIRE(checked);
        CHECK(std::string(checked->what()) == target.string() + ": cannot write: Is a directory");
    }
    SECTION("the image does not match its size") {
        const fs::path target = folder / "image_test_keep.png";
        write_text(target, old_bytes);
        rt::Image broken = image;
        broken.rgb.pop_back();
        const auto error = error_of([&] { rt::write_image(target.string(), broken, rt::Tonemap::clamp); });
        REQUIRE(error);
        CHECK(error->exit_code() == 1);
        CHECK(file_text(target) == old_bytes);
        CHECK(entries(folder) == std::vector<std::string>{"image_test_keep.png"});
    }
}

TEST_CASE("a successful write replaces the file and leaves no temporary behind", "[image]") {
    const fs::path folder = scratch_dir("image_test_replace");
    const fs::path target = folder / "image_test_out.ppm";
    write_text(target, "old contents that are longer than the new image file, to catch a missing truncate\n");
    REQUIRE_NOTHROW(rt::check_output_path(target.string()));
    rt::write_image(target.string(), filled(1, 1, 1.f), rt::Tonemap::clamp);
    CHECK(file_text(target) == "P6\n1 1\n255\n\xff\xff\xff");
    CHECK(entries(folder) == std::vector<std::string>{"image_test_out.ppm"});
}

TEST_CASE("read_image names the file when it cannot read it", "[image]") {
    const fs::path folder = scratch_dir("image_test_read_errors");
    const auto expect_error = [](const std::string& path, const std::string& contains) {
        const auto error = error_of([&] { (void)rt::read_image(path); });
        REQUIRE(error);
        CHECK(error->exit_code() == 2);
        CHECK_THAT(error->what(), Catch::StartsWith(path + ": ") && Catch::Contains(contains));
    };
    expect_error((folder / "image_test_missing.png").string(), "No such file or directory");

    write_text(folder / "image_test_garbage.png", "this is not an image");
    expect_error((folder / "image_test_garbage.png").string(), "not a PNG, PPM (P6) or Radiance HDR image");

    write_text(folder / "image_test_truncated.ppm", "P6\n4 4\n255\nabc");
    expect_error((folder / "image_test_truncated.ppm").string(), "truncated PPM");

    write_text(folder / "image_test_16bit.ppm", "P6\n1 1\n65535\n\0\0\0\0\0\0");
    expect_error((folder / "image_test_16bit.ppm").string(), "maxval 65535");

    write_text(folder / "image_test_header.ppm", "P6\n4 x\n255\n");
    expect_error((folder / "image_test_header.ppm").string(), "malformed PPM header");

    write_text(folder / "image_test_ascii.ppm", "P3\n1 1\n255\n0 0 0\n");
    expect_error((folder / "image_test_ascii.ppm").string(), "P3");

    const std::string png = (folder / "image_test_cut.png").string();
    rt::write_image(png, ldr_pattern(), rt::Tonemap::clamp);
    write_text(png, file_text(png).substr(0, 40));
    expect_error(png, "malformed PNG");
}

TEST_CASE("diff of an image with itself: nothing differs, PSNR infinite", "[image]") {
    const rt::Image image = ldr_pattern();
    for (const bool hdr : {false, true}) {
        const rt::ImageDiff diff = rt::diff_images(image, image, hdr);
        CHECK(diff.differing_pixels == 0);
        CHECK(diff.max_diff == 0);
        CHECK(std::isinf(diff.psnr_db));
        CHECK(diff.psnr_db > 0);
    }
}

TEST_CASE("diff with one pixel changed", "[image]") {
    SECTION("8-bit: 8x5 image of 51s, one pixel 102 in every channel") {
        // MSE = 3 * 51^2 / (8 * 5 * 3) = 51^2 / 40; PSNR = 10 log10(255^2 * 40 / 51^2) = 10 log10(25 * 40) = 30 dB.
        const rt::Image a = filled(8, 5, 0.2f);
        rt::Image b = a;
        const std::size_t pixel = (2 * 8 + 5) * 3;
        b.rgb[pixel] = b.rgb[pixel + 1] = b.rgb[pixel + 2] = 0.4f;
        const rt::ImageDiff diff = rt::diff_images(a, b, false);
        CHECK(diff.differing_pixels == 1);
        CHECK(diff.max_diff == 51);
        CHECK(diff.psnr_db == Approx(30.0).epsilon(1e-12));
    }
    SECTION("8-bit: differences below one 8-bit step do not count") {
        const rt::Image a = filled(2, 2, 0.2f);
        rt::Image b = a;
        b.rgb[0] = 0.2f + 0.5f / 255.f * 0.9f;  // still rounds to 51
        b.rgb[5] = 2.f;                          // clamps to 255, 204 steps above 51
        const rt::ImageDiff diff = rt::diff_images(a, b, false);
        CHECK(diff.differing_pixels == 1);
        CHECK(diff.max_diff == 204);
    }
    SECTION("linear: 2x1 image, one channel from 0.25 to 0.75") {
        // MSE = 0.5^2 / 6 = 1/24; PSNR = 10 log10(24) = 10 (log10 8 + log10 3) = 13.8021 dB.
        rt::Image a = filled(2, 1, 0.25f);
        rt::Image b = a;
        b.rgb[4] = 0.75f;
        const rt::ImageDiff diff = rt::diff_images(a, b, true);
        CHECK(diff.differing_pixels == 1);
        CHECK(diff.max_diff == 0.5);
        CHECK(diff.psnr_db == Approx(13.80211).epsilon(1e-6));
    }
    SECTION("linear: NaN against a number differs without bound; NaN against NaN does not") {
        rt::Image a = one_pixel(nan_value, nan_value, 1.f);
        rt::Image b = one_pixel(nan_value, 0.f, 1.f);
        const rt::ImageDiff diff = rt::diff_images(a, b, true);
        CHECK(diff.differing_pixels == 1);
        CHECK(std::isinf(diff.max_diff));
    }
}

TEST_CASE("diff of images of different sizes is bad usage naming both sizes", "[image]") {
    const auto error = error_of([] { (void)rt::diff_images(filled(4, 4, 0.f), filled(2, 3, 0.f), false); });
    REQUIRE(error);
    CHECK(error->exit_code() == 2);
    CHECK_THAT(error->what(), Catch::Contains("4x4") && Catch::Contains("2x3"));
}
