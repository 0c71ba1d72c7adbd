// PNG encoding for 8-bit RGB (PNG spec, ISO/IEC 15948): filter, deflate in bands, chunk and CRC.
//
// One zlib stream is the concatenation of raw deflate streams, one per band of rows: every band but
// the last ends with a sync flush (an empty stored block on a byte boundary), so a decoder reads
// them as one stream; the Adler-32 of the whole is combined from the bands' (zlib's
// adler32_combine). Bands are independent, so they compress in parallel; their size is fixed, so
// the file does not depend on the thread count. This is how pigz parallelises gzip.
#include "image/png.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstring>
#include <stdexcept>
#include <thread>

namespace rt {

namespace {

using Bytes = std::vector<std::uint8_t>;

/// Rows per independently deflated band: large enough that the 32 KiB window restarts cost
/// little (< 1% on renders), small enough to share a 1080p frame among cores.
constexpr int band_rows = 64;

struct Band {
    Bytes deflated;
    uLong adler = 1;
    uLong raw_size = 0;
};

/// The band's rows, each a filter-type byte (1 = Sub: each byte minus the byte 3 to its left)
/// and the filtered row; Sub suits renders (smooth gradients) and costs one subtraction a byte.
Band deflate_band(const std::uint8_t* rgb, int width, int row0, int rows, bool last) {
    const std::size_t stride = std::size_t(width) * 3;
    Bytes filtered(std::size_t(rows) * (stride + 1));
    for (int r = 0; r < rows; ++r) {
        const std::uint8_t* in = rgb + std::size_t(row0 + r) * stride;
        std::uint8_t* out = filtered.data() + std::size_t(r) * (stride + 1);
        out[0] = 1;
        std::memcpy(out + 1, in, std::min<std::size_t>(3, stride));
        for (std::size_t i = 3; i < stride; ++i) out[1 + i] = std::uint8_t(in[i] - in[i - 3]);
    }

    Band band;
    band.raw_size = uLong(filtered.size());
    band.adler = adler32(1, filtered.data(), uInt(filtered.size()));
    z_stream z{};
    // Level 1 with raw deflate (windowBits -15): the zlib header is written once for all bands.
    if (deflateInit2(&z, 1, Z_DEFLATED, -15, 8, Z_DEFAULT_STRATEGY) != Z_OK) throw std::bad_alloc();
    band.deflated.resize(deflateBound(&z, uLong(filtered.size())) + 16);
    z.next_in = filtered.data();
    z.avail_in = uInt(filtered.size());
    z.next_out = band.deflated.data();
    z.avail_out = uInt(band.deflated.size());
    const int status = deflate(&z, last ? Z_FINISH : Z_SYNC_FLUSH);
    const bool complete = last ? status == Z_STREAM_END : (status == Z_OK && z.avail_in == 0);
    band.deflated.resize(band.deflated.size() - z.avail_out);
    deflateEnd(&z);
    if (!complete) throw std::runtime_error("PNG: deflate failed");
    return band;
}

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

Bytes encode_png_rgb8(const std::uint8_t* rgb, int width, int height) {
    const int band_count = (height + band_rows - 1) / band_rows;
    std::vector<Band> bands(static_cast<std::size_t>(band_count));
    std::atomic<int> next{0};
    const auto work = [&] {
        for (int b = next++; b < band_count; b = next++) {
            const int row0 = b * band_rows;
            bands[std::size_t(b)] = deflate_band(rgb, width, row0, std::min(band_rows, height - row0), b == band_count - 1);
        }
    };
    const int helpers = std::min(band_count, int(std::max(1u, std::thread::hardware_concurrency()))) - 1;
    std::vector<std::thread> pool;
    pool.reserve(std::size_t(std::max(0, helpers)));
    for (int t = 0; t < helpers; ++t) pool.emplace_back(work);
    work();
    for (std::thread& t : pool) t.join();

    Bytes stream{0x78, 0x01};  // zlib header: deflate, 32 KiB window, fastest-level hint (FCHECK so 0x7801 % 31 == 0)
    uLong adler = 1;
    for (const Band& band : bands) {
        stream.insert(stream.end(), band.deflated.begin(), band.deflated.end());
        adler = adler32_combine(adler, band.adler, z_off_t(band.raw_size));
    }
    put_u32(stream, std::uint32_t(adler));

    Bytes out{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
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

}  // namespace rt
