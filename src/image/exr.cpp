// OpenEXR output through an in-memory stream, so the file is written by the same atomic writer as the others.
#include "image/exr.h"

#include <cmath>
#include <cstring>

#ifdef RT_HAVE_OPENEXR
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfOutputFile.h>
#endif

namespace rt {

#ifdef RT_HAVE_OPENEXR

namespace {

/// Imf::OStream over a byte vector (OpenEXR seeks back to write its line offset table).
class MemoryStream final : public Imf::OStream {
public:
    MemoryStream() : Imf::OStream("<memory>") {}
    void write(const char c[], int n) override {
        const std::size_t end = at_ + std::size_t(n);
        if (end > bytes.size()) bytes.resize(end);
        std::memcpy(bytes.data() + at_, c, std::size_t(n));
        at_ = end;
    }
    uint64_t tellp() override { return at_; }
    void seekp(uint64_t pos) override { at_ = std::size_t(pos); }

    std::vector<std::uint8_t> bytes;

private:
    std::size_t at_ = 0;
};

}  // namespace

bool exr_supported() { return true; }

std::vector<std::uint8_t> encode_exr(const Image& image) {
    std::vector<float> rgb(image.rgb.size());
    for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = std::isnan(image.rgb[i]) ? 0.f : image.rgb[i];
    Imf::Header header(image.width, image.height);
    header.compression() = Imf::ZIP_COMPRESSION;
    const char* names[3] = {"R", "G", "B"};
    Imf::FrameBuffer frame;
    for (int c = 0; c < 3; ++c) {
        header.channels().insert(names[c], Imf::Channel(Imf::FLOAT));
        frame.insert(names[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(rgb.data() + c), 3 * sizeof(float),
                                          3 * sizeof(float) * std::size_t(image.width)));
    }
    MemoryStream stream;
    {
        Imf::OutputFile file(stream, header, 1);
        file.setFrameBuffer(frame);
        file.writePixels(image.height);
    }
    return std::move(stream.bytes);
}

#else

bool exr_supported() { return false; }
std::vector<std::uint8_t> encode_exr(const Image&) { return {}; }

#endif

}  // namespace rt
