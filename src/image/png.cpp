// PNG encoding for 8-bit RGB (PNG spec, ISO/IEC 15948): filter, deflate in bands, chunk and CRC.
//
// One zlib stream is the concatenation of raw deflate streams, one per band of rows: every band but
// the last ends with a sync flush (an empty stored block on a byte boundary), so a decoder reads
// them as one stream; the Adler-32 of the whole is combined from the bands' (zlib's
// adler32_combine). Bands are independent, so they compress in parallel; their size depends on
// the image's height alone (png_bands), so the file does not depend on the thread count. This
// is how pigz parallelises gzip.
#include "image/png.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstring>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "core/worker_pool.h"

namespace rt {

namespace {

using Bytes = std::vector<std::uint8_t>;

/// Rows per independently deflated band at most: large enough that the 32 KiB window restarts
/// cost little (< 1% on renders), small enough to share a 1080p frame among cores.
constexpr int max_band_rows = 64;

struct Band {
    Bytes deflated;
    uLong adler = 1;
    uLong raw_size = 0;
};

/// The Sub filter of one row of `stride` bytes: out[i] = in[i] - in[i - 3] (mod 256), the first
/// pixel as it is. SIMD: 16 bytes at a time through fixed-size local arrays, which the compiler
/// turns into one psubb (vectorising the plain loop needs a run-time aliasing check it did not make).
void sub_filter(std::uint8_t* out, const std::uint8_t* in, std::size_t stride) {
    std::memcpy(out, in, std::min<std::size_t>(3, stride));
    std::size_t i = 3;
    for (; i + 16 <= stride; i += 16) {
        std::uint8_t a[16], b[16], d[16];
        std::memcpy(a, in + i, 16);
        std::memcpy(b, in + i - 3, 16);
        for (int k = 0; k < 16; ++k) d[k] = std::uint8_t(a[k] - b[k]);
        std::memcpy(out + i, d, 16);
    }
    for (; i < stride; ++i) out[i] = std::uint8_t(in[i] - in[i - 3]);
}

/// One compressing thread: a deflate stream reset for every band, and buffers reused across
/// bands, so a frame touches about 1 MB per thread instead of three whole-image copies (in this
/// VM each first touch of a page costs a fault; see docs/benchmarks.md, "Writing the picture").
class BandEncoder {
public:
    explicit BandEncoder(int width) : stride_(std::size_t(width) * 3) {
        // Level 1, Z_RLE (matches of distance 1 only: after the Sub filter a render's runs are
        // what there is to find), raw deflate (windowBits -15: the zlib header is written once for
        // all bands). Z_RLE measured faster and smaller than level 1's hash chains on renders.
        if (deflateInit2(&z_, 1, Z_DEFLATED, -15, 8, Z_RLE) != Z_OK) throw std::bad_alloc();
        rgb_.resize(std::size_t(max_band_rows) * stride_);
        filtered_.resize(std::size_t(max_band_rows) * (stride_ + 1));
        out_.resize(deflateBound(&z_, uLong(filtered_.size())) + 16);
    }
    BandEncoder(const BandEncoder&) = delete;
    BandEncoder& operator=(const BandEncoder&) = delete;
    ~BandEncoder() { deflateEnd(&z_); }

    /// The band's rows, each a filter-type byte (1 = Sub: each byte minus the byte 3 to its
    /// left) and the filtered row; Sub suits renders (smooth gradients) and costs one
    /// subtraction a byte. Every band but the last ends with a sync flush.
    Band encode(const Rgb8Rows& rows, int row0, int count, bool last) {
        rows(row0, count, rgb_.data());
        const std::size_t size = std::size_t(count) * (stride_ + 1);
        for (int r = 0; r < count; ++r) {
            const std::uint8_t* in = rgb_.data() + std::size_t(r) * stride_;
            std::uint8_t* out = filtered_.data() + std::size_t(r) * (stride_ + 1);
            out[0] = 1;
            sub_filter(out + 1, in, stride_);
        }
        Band band;
        band.raw_size = uLong(size);
        band.adler = adler32(1, filtered_.data(), uInt(size));
        if (deflateReset(&z_) != Z_OK) throw std::runtime_error("PNG: deflate failed");
        z_.next_in = filtered_.data();
        z_.avail_in = uInt(size);
        z_.next_out = out_.data();
        z_.avail_out = uInt(out_.size());
        const int status = deflate(&z_, last ? Z_FINISH : Z_SYNC_FLUSH);
        const bool complete = last ? status == Z_STREAM_END : (status == Z_OK && z_.avail_in == 0);
        if (!complete) throw std::runtime_error("PNG: deflate failed");
        band.deflated.assign(out_.begin(), out_.end() - std::ptrdiff_t(z_.avail_out));
        return band;
    }

private:
    std::size_t stride_;
    z_stream z_{};
    Bytes rgb_, filtered_, out_;
};

void put_u32(Bytes& out, std::uint32_t v) {
    const std::array<std::uint8_t, 4> b{std::uint8_t(v >> 24), std::uint8_t(v >> 16), std::uint8_t(v >> 8),
                                        std::uint8_t(v)};
    out.insert(out.end(), b.begin(), b.end());
}

/// Appends one chunk: length, type, data, CRC-32 of type and data.
void put_chunk(Bytes& out, const char* type, const std::uint8_t* data, std::size_t size) {
    put_u32(out, std::uint32_t(size));
    const std::size_t start = out.size();
    out.insert(out.end(), type, type + 4);
    out.insert(out.end(), data, data + size);
    put_u32(out, std::uint32_t(crc32(0, out.data() + start, uInt(out.size() - start))));
}

}  // namespace

int png_bands(int height) {
    int bands = (height + max_band_rows - 1) / max_band_rows;
    if (bands > 1 && bands % 2 != 0) ++bands;
    return std::max(bands, 1);
}

int png_band_start(int height, int bands, int band) {
    return int(std::int64_t(band) * height / bands);
}

Bytes encode_png_rows(int width, int height, const Rgb8Rows& rows, int threads) {
    const int band_count = png_bands(height);
    std::vector<Band> bands(static_cast<std::size_t>(band_count));
    std::atomic<int> next{0};
    std::exception_ptr failure;
    std::mutex failure_lock;
    const auto work = [&] {
        try {
            BandEncoder encoder(width);
            for (int b = next++; b < band_count; b = next++) {
                const int row0 = png_band_start(height, band_count, b);
                bands[std::size_t(b)] = encoder.encode(rows, row0, png_band_start(height, band_count, b + 1) - row0,
                                                       b == band_count - 1);
            }
        } catch (...) {
            const std::lock_guard<std::mutex> hold(failure_lock);
            if (!failure) failure = std::current_exception();
            next = band_count;
        }
    };
    // The process's kept threads (core/worker_pool.h): after a render they are there already,
    // their malloc arenas warm, so an encode starts no thread and first-touches no new arena.
    const int hardware = int(std::max(1u, std::thread::hardware_concurrency()));
    worker_pool().run(std::min(band_count, threads > 0 ? threads : hardware), [&](int) { work(); });
    if (failure) std::rethrow_exception(failure);

    std::size_t deflated = 0;
    for (const Band& band : bands) deflated += band.deflated.size();
    Bytes stream{0x78, 0x01};  // zlib header: deflate, 32 KiB window, fastest-level hint (FCHECK so 0x7801 % 31 == 0)
    stream.reserve(deflated + 6);
    uLong adler = 1;
    for (const Band& band : bands) {
        stream.insert(stream.end(), band.deflated.begin(), band.deflated.end());
        adler = adler32_combine(adler, band.adler, z_off_t(band.raw_size));
    }
    put_u32(stream, std::uint32_t(adler));

    Bytes out{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    out.reserve(stream.size() + 64 + 12 * (stream.size() >> 30));
    Bytes ihdr;
    put_u32(ihdr, std::uint32_t(width));
    put_u32(ihdr, std::uint32_t(height));
    ihdr.insert(ihdr.end(), {8, 2, 0, 0, 0});  // 8 bits, truecolour, deflate, adaptive filtering, no interlace
    put_chunk(out, "IHDR", ihdr.data(), ihdr.size());
    // IDAT chunks of at most 1 GiB each (a chunk's length field is limited to 2^31 - 1).
    constexpr std::size_t max_idat = std::size_t(1) << 30;
    for (std::size_t at = 0; at < stream.size(); at += max_idat)
        put_chunk(out, "IDAT", stream.data() + at, std::min(max_idat, stream.size() - at));
    put_chunk(out, "IEND", nullptr, 0);
    return out;
}

Bytes encode_png_rgb8(const std::uint8_t* rgb, int width, int height, int threads) {
    const std::size_t stride = std::size_t(width) * 3;
    return encode_png_rows(width, height, [rgb, stride](int row0, int rows, std::uint8_t* out) {
        std::memcpy(out, rgb + std::size_t(row0) * stride, std::size_t(rows) * stride);
    }, threads);
}

}  // namespace rt
