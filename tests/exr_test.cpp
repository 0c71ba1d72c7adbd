// OpenEXR output (image/exr.h): the film's linear values, exactly, read back with OpenEXR itself.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

#include "image/exr.h"
#include "image/image.h"

#ifdef RT_HAVE_OPENEXR
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#endif

TEST_CASE("write_image writes .exr as float RGB with the film's values, no tonemap", "[image][exr]") {
    if (!rt::exr_supported()) {
        WARN("built without OpenEXR: .exr is refused");
        const rt::Image one{1, 1, {0.5f, 0.5f, 0.5f}};
        REQUIRE_THROWS_WITH(rt::write_image("a.exr", one, rt::Tonemap::clamp), Catch::Contains("no OpenEXR support"));
        return;
    }
#ifdef RT_HAVE_OPENEXR
    const std::filesystem::path dir = std::filesystem::path(RT_TEST_TMP) / "exr";
    std::filesystem::create_directories(dir);
    rt::Image image;
    image.width = 19;
    image.height = 7;
    for (int i = 0; i < image.width * image.height * 3; ++i) image.rgb.push_back(float(i) * 0.037f - 0.5f);
    image.rgb[4] = 1e30f;                                       // above any 8-bit range: kept
    image.rgb[5] = std::numeric_limits<float>::quiet_NaN();    // NaN: written as 0
    const std::string path = (dir / "ramp.exr").string();
    rt::write_image(path, image, rt::Tonemap::srgb);

    Imf::InputFile file(path.c_str());
    const Imath::Box2i window = file.header().dataWindow();
    REQUIRE(window.max.x - window.min.x + 1 == image.width);
    REQUIRE(window.max.y - window.min.y + 1 == image.height);
    for (const char* name : {"R", "G", "B"}) {
        const Imf::Channel* channel = file.header().channels().findChannel(name);
        REQUIRE(channel != nullptr);
        CHECK(channel->type == Imf::FLOAT);
    }
    rt::PixelVector back(image.rgb.size());
    Imf::FrameBuffer frame;
    const char* names[3] = {"R", "G", "B"};
    for (int c = 0; c < 3; ++c)
        frame.insert(names[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(back.data() + c), 3 * sizeof(float),
                                          3 * sizeof(float) * std::size_t(image.width)));
    file.setFrameBuffer(frame);
    file.readPixels(window.min.y, window.max.y);
    image.rgb[5] = 0.f;
    CHECK(back == image.rgb);
#endif
}
