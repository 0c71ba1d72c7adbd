// OpenEXR output through an in-memory stream: the module raylanes_exr.so, opened only when a .exr is written (image/exr.h).
#include <cmath>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfOutputFile.h>

#include "image/exr_module.h"

namespace {

/// Imf::OStream over a byte vector (OpenEXR seeks back to write its line offset table).
class MemoryStream final : public Imf::OStream {
public:
    explicit MemoryStream(std::vector<std::uint8_t>& bytes) : Imf::OStream("<memory>"), bytes_(bytes) {}
    void write(const char c[], int n) override {
        const std::size_t end = at_ + std::size_t(n);
        if (end > bytes_.size()) bytes_.resize(end);
        std::memcpy(bytes_.data() + at_, c, std::size_t(n));
        at_ = end;
    }
    uint64_t tellp() override { return at_; }
    void seekp(uint64_t pos) override { at_ = std::size_t(pos); }

private:
    std::vector<std::uint8_t>& bytes_;
    std::size_t at_ = 0;
};

}  // namespace

extern "C" __attribute__((visibility("default"))) int rt_exr_encode(const float* rgb, int width, int height,
                                                                    std::vector<std::uint8_t>* out,
                                                                    std::string* error) {
    try {
        std::vector<float> pixels(std::size_t(width) * std::size_t(height) * 3);
        for (std::size_t i = 0; i < pixels.size(); ++i) pixels[i] = std::isnan(rgb[i]) ? 0.f : rgb[i];
        Imf::Header header(width, height);
        header.compression() = Imf::ZIP_COMPRESSION;
        const char* names[3] = {"R", "G", "B"};
        Imf::FrameBuffer frame;
        for (int c = 0; c < 3; ++c) {
            header.channels().insert(names[c], Imf::Channel(Imf::FLOAT));
            frame.insert(names[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(pixels.data() + c), 3 * sizeof(float),
                                              3 * sizeof(float) * std::size_t(width)));
        }
        out->clear();
        MemoryStream stream(*out);
        Imf::OutputFile file(stream, header, 1);
        file.setFrameBuffer(frame);
        file.writePixels(height);
        return 1;
    } catch (const std::exception& e) {
        // OpenEXR's exceptions stay inside the module: the caller gets one line.
        *error = e.what();
        return 0;
    }
}
