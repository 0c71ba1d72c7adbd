// Image readers: PNG and Radiance HDR through stb_image, binary PPM (P6) by hand; the format is
// told by the file's first bytes, not its name.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <stb_image.h>

#include <cerrno>
#include <climits>
#include <cstring>
#include <memory>
#include <string_view>
#include <type_traits>

#include "core/error.h"
#include "core/input_file.h"
#include "image/image.h"

namespace rt {

namespace {

using Bytes = std::vector<std::uint8_t>;

bool starts_with(const Bytes& bytes, const char* magic) {
    const std::size_t n = std::strlen(magic);
    return bytes.size() >= n && std::memcmp(bytes.data(), magic, n) == 0;
}

/// The most pixels one byte of a file can encode. PNG: deflate expands at most 1032:1 (RFC 1951:
/// a 258-byte match per 2 bits at best) and a 1-bit greyscale pixel is 1/8 of a byte. Radiance
/// HDR as stb_image reads it: flat 4-byte pixels, or run-length scanlines whose 2-byte runs
/// repeat one of a pixel's 4 components at most 127 times.
constexpr double max_png_pixels_per_byte = 1032.0 * 8.0;
constexpr double max_hdr_pixels_per_byte = 127.0 / 8.0;

/// Whether the run-length scanlines of a Radiance HDR file are all there. stb_image (Debian 12's)
/// reads zeros past the end of its input and loops forever on a truncated run-length scanline
/// (a zero count there makes no progress; found by fuzzing). This walks the scanlines as its
/// decoder does, bounds-checked; values stb_image refuses itself (bad lengths, runs too long)
/// are left to it, and so are headers it does not accept.
bool hdr_scanlines_complete(const Bytes& bytes) {
    int width = 0, height = 0, channels = 0;
    if (!stbi_info_from_memory(bytes.data(), static_cast<int>(bytes.size()), &width, &height, &channels))
        return true;
    if (width < 8 || width >= 32768) return true;  // stb_image reads those flat, never looping
    const char* data = reinterpret_cast<const char*>(bytes.data());
    const std::string_view text(data, bytes.size());
    // The header's lines follow the magic line; stb_image ends it at the first line that is
    // empty or starts with a NUL byte. Then the resolution line, "-Y H +X W".
    std::size_t pos = text.find('\n');
    while (pos != std::string_view::npos && pos + 1 < text.size() && text[pos + 1] != '\n' && text[pos + 1] != '\0')
        pos = text.find('\n', pos + 1);
    if (pos == std::string_view::npos || pos + 1 >= text.size()) return true;
    pos = text.find('\n', pos + 1);  // the end of the empty line
    if (pos == std::string_view::npos) return true;
    pos = text.find('\n', pos + 1);  // the end of the resolution line
    if (pos == std::string_view::npos) return true;
    ++pos;
    const std::size_t n = bytes.size();
    for (long long row = 0; row < height; ++row) {
        if (pos + 4 > n) return false;
        if (bytes[pos] != 2 || bytes[pos + 1] != 2 || (bytes[pos + 2] & 0x80)) return true;  // flat from here
        if (((bytes[pos + 2] << 8) | bytes[pos + 3]) != width) return true;  // stb_image refuses it
        pos += 4;
        for (int k = 0; k < 4; ++k) {
            for (int i = 0; i < width;) {
                if (pos >= n) return false;
                int count = bytes[pos++];
                if (count > 128) {
                    count -= 128;
                    ++pos;  // the run's value
                } else {
                    pos += static_cast<std::size_t>(count);
                }
                if (count > width - i) return true;  // stb_image refuses it
                if (pos > n) return false;
                i += count;
            }
        }
    }
    return true;
}

/// Whether every chunk of a PNG lies within the file, up to IEND. stb_image sizes its buffer
/// for the compressed data from the chunk lengths before it reads them, so a 75-byte file
/// whose chunk claims 2 GB made it allocate that much (found by fuzzing).
bool png_chunks_within_file(const Bytes& bytes) {
    std::size_t pos = 8;  // past the signature
    while (pos + 12 <= bytes.size()) {
        const std::uint64_t length = (std::uint64_t{bytes[pos]} << 24) | (std::uint64_t{bytes[pos + 1]} << 16) |
                                     (std::uint64_t{bytes[pos + 2]} << 8) | bytes[pos + 3];
        if (length > bytes.size() - pos - 12) return false;
        if (std::memcmp(&bytes[pos + 4], "IEND", 4) == 0) return true;
        pos += 12 + static_cast<std::size_t>(length);
    }
    return false;
}

/// A PNG or HDR decoded by stb_image into 3 channels, each divided by `divisor`;
/// `what` names the format in errors. `max_pixels_per_byte` bounds the size the header may
/// claim by what the file's bytes can encode, checked before stb_image allocates the image:
/// otherwise a 57-byte HDR claiming 13000x13000 makes it allocate 2 GB and spend minutes
/// filling it (found by fuzzing, docs/security.md).
template <class T, class Load>
Image load_with_stb(const std::string& path, const Bytes& bytes, const char* what, Load load, float divisor,
                    double max_pixels_per_byte) {
    if (bytes.size() > static_cast<std::size_t>(INT_MAX))
        throw Error(path + ": cannot read: " + what + " file larger than 2 GiB", 2);
    int width = 0, height = 0, channels = 0;
    if (stbi_info_from_memory(bytes.data(), static_cast<int>(bytes.size()), &width, &height, &channels) &&
        double(width) * double(height) > max_pixels_per_byte * double(bytes.size()))
        throw Error(path + ": malformed " + what + ": its header claims " + std::to_string(width) + "x" +
                        std::to_string(height) + " pixels, more than its " + std::to_string(bytes.size()) +
                        " bytes can hold",
                    2);
    if constexpr (std::is_same_v<T, float>) {  // HDR
        if (!hdr_scanlines_complete(bytes))
            throw Error(path + ": malformed HDR: its run-length scanlines end early", 2);
    }
    const std::unique_ptr<T, void (*)(void*)> data(
        load(bytes.data(), static_cast<int>(bytes.size()), &width, &height, &channels, 3), stbi_image_free);
    if (!data) throw Error(path + ": malformed " + what + ": " + stbi_failure_reason(), 2);
    Image image;
    image.width = width;
    image.height = height;
    const std::size_t n = std::size_t(width) * std::size_t(height) * 3;
    image.rgb.resize(n);
    for (std::size_t i = 0; i < n; ++i) image.rgb[i] = static_cast<float>(data.get()[i]) / divisor;
    return image;
}

/// Binary PPM: "P6", width, height, maxval (255), each separated by whitespace and `#` comments
/// (netpbm), then exactly one whitespace character and width x height x 3 bytes, top row first.
class PpmReader {
public:
    PpmReader(const std::string& path, const Bytes& bytes) : path_(path), bytes_(bytes) {}

    Image read() {
        pos_ = 2;  // past "P6"
        if (!at_separator()) throw malformed("expected whitespace after P6");
        const long long width = number("width");
        const long long height = number("height");
        const long long maxval = number("maxval");
        if (width < 1 || height < 1)
            throw malformed("size " + std::to_string(width) + "x" + std::to_string(height) + " is empty");
        if (maxval != 255)
            throw Error(path_ + ": unsupported PPM maxval " + std::to_string(maxval) + " (only 255)", 2);
        // One whitespace character ends the header; netpbm reads a comment there as that character.
        if (pos_ < bytes_.size() && bytes_[pos_] == '#') {
            skip_comment();
        } else if (!at_space()) {
            throw malformed("expected whitespace after the maxval");
        }
        ++pos_;
        const unsigned long long needed = static_cast<unsigned long long>(width) *
                                          static_cast<unsigned long long>(height) * 3ULL;
        const std::size_t available = bytes_.size() > pos_ ? bytes_.size() - pos_ : 0;
        if (needed > available)
            throw Error(path_ + ": truncated PPM: " + std::to_string(width) + "x" + std::to_string(height) +
                            " needs " + std::to_string(needed) + " bytes of pixels, found " +
                            std::to_string(available),
                        2);
        Image image;
        image.width = static_cast<int>(width);
        image.height = static_cast<int>(height);
        image.rgb.resize(needed);
        for (std::size_t i = 0; i < needed; ++i) image.rgb[i] = static_cast<float>(bytes_[pos_ + i]) / 255.f;
        return image;
    }

private:
    Error malformed(const std::string& what) const {
        return Error(path_ + ": malformed PPM header: " + what, 2);
    }

    bool at_space() const {
        if (pos_ >= bytes_.size()) return false;
        const std::uint8_t c = bytes_[pos_];
        return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
    }
    bool at_separator() const { return at_space() || (pos_ < bytes_.size() && bytes_[pos_] == '#'); }

    /// Moves to the newline (or end) that closes the comment starting at pos_.
    void skip_comment() {
        while (pos_ < bytes_.size() && bytes_[pos_] != '\n' && bytes_[pos_] != '\r') ++pos_;
        if (pos_ >= bytes_.size()) throw malformed("unterminated comment");
    }

    /// Whitespace and comments, then a decimal number up to INT_MAX followed by a separator.
    long long number(const char* what) {
        while (at_separator()) {
            if (bytes_[pos_] == '#') skip_comment();
            ++pos_;
        }
        if (pos_ >= bytes_.size() || bytes_[pos_] < '0' || bytes_[pos_] > '9')
            throw malformed(std::string("expected the ") + what);
        long long value = 0;
        while (pos_ < bytes_.size() && bytes_[pos_] >= '0' && bytes_[pos_] <= '9') {
            value = value * 10 + (bytes_[pos_] - '0');
            if (value > INT_MAX) throw malformed(std::string(what) + " too large");
            ++pos_;
        }
        if (!at_separator()) throw malformed(std::string("expected whitespace after the ") + what);
        return value;
    }

    const std::string& path_;
    const Bytes& bytes_;
    std::size_t pos_ = 0;
};

}  // namespace

Image read_image(const std::string& path, bool* is_hdr) {
    return decode_image(read_input_file(path, "image"), path, is_hdr);
}

Image decode_image(const std::string& text, const std::string& path, bool* is_hdr) {
    const Bytes bytes(text.begin(), text.end());
    bool hdr = false;
    Image image;
    if (starts_with(bytes, "\x89PNG\r\n\x1a\n")) {
        if (!png_chunks_within_file(bytes))
            throw Error(path + ": malformed PNG: a chunk runs past the end of the file", 2);
        image = load_with_stb<stbi_uc>(path, bytes, "PNG", stbi_load_from_memory, 255.f, max_png_pixels_per_byte);
    } else if (starts_with(bytes, "P6")) {
        image = PpmReader(path, bytes).read();
    } else if (bytes.size() >= 2 && bytes[0] == 'P' && bytes[1] >= '1' && bytes[1] <= '7') {
        throw Error(path + ": unsupported netpbm format P" + std::string(1, char(bytes[1])) +
                        " (only binary PPM, P6)",
                    2);
    } else if (bytes.size() <= static_cast<std::size_t>(INT_MAX) &&
               stbi_is_hdr_from_memory(bytes.data(), static_cast<int>(bytes.size()))) {
        image = load_with_stb<float>(path, bytes, "HDR", stbi_loadf_from_memory, 1.f, max_hdr_pixels_per_byte);
        hdr = true;
    } else {
        throw Error(path + ": not a PNG, PPM (P6) or Radiance HDR image", 2);
    }
    if (is_hdr) *is_hdr = hdr;
    return image;
}

}  // namespace rt
