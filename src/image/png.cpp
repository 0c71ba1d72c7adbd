// PNG encoding for 8-bit RGB (PNG spec, ISO/IEC 15948): filter, deflate in bands, chunk and CRC.
//
// One zlib stream is the concatenation of raw deflate streams, one per band of rows: every band but
// the last ends with a sync flush (an empty stored block on a byte boundary), so a decoder reads
// them as one stream; the Adler-32 of the whole is combined from the bands' (zlib's
// adler32_combine). Bands are independent, so they compress in parallel; their size depends on
// the image's width and height alone (png_bands), so the file does not depend on the thread
// count. This is how pigz parallelises gzip.
#include "image/png.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "core/frame_memory.h"
#include "core/worker_pool.h"

namespace rt {

namespace {

using Bytes = std::vector<std::uint8_t>;

/// Rows per independently deflated band at most: large enough that the 32 KiB window restarts
/// cost little (< 1% on renders), small enough to share a 1080p frame among cores.
constexpr int max_band_rows = 64;

/// Filtered bytes per band at most (when a row is not larger): below the point where zlib slides
/// its window. zlib's fill_window moves the 64 KiB window down by 32 KiB once the read position
/// reaches 2 * 32768 - 262 = 65274 (w_size + MAX_DIST, deflate.c), and every slide rewrites the
/// whole hash table and chain array (slide_hash: 64 Ki entries, two per byte read, at any strategy
/// and even though Z_RLE never reads them). A band that stays below that point is never slid: on
/// the 1024-pixel-wide small frame, 21-row bands deflate in 0.68x the time of 64-row bands, and
/// the file is 0.2% smaller (docs/benchmarks.md, "Small frames and two threads, session 10").
constexpr std::size_t max_band_bytes = 65024;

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

}  // namespace

std::uint32_t adler32_update(std::uint32_t adler, const std::uint8_t* data, std::size_t size) {
    // Byte by byte (RFC 1950): s1 += b; s2 += s1, both mod 65521. Over a block of n chunks of 32
    // bytes b[j][k] that is s1 += sum b[j][k] and s2 += 32 n s1 + sum b[j][k] (32 (n - j) - k):
    // each lane k keeps sum[k] = sum over j of b[j][k] and acc[k] = sum over j of (n - j) b[j][k]
    // (acc += sum after each chunk), and s2 += 32 n s1 + 32 sum acc[k] - sum k sum[k]. Lanes are
    // independent, so the chunk loop is a few vector operations per 16 bytes (widen, two adds per
    // four lanes) instead of two dependent adds per byte; at 128 chunks acc[k] <= 255 * 128 * 129 / 2
    // stays far below 2^32.
    // SIMD: GCC vectorises the fixed 32-lane loops (paddd on widened bytes at SSE2).
    constexpr std::uint64_t mod = 65521;
    constexpr std::size_t chunk = 32, block_chunks = 128;
    std::uint64_t s1 = adler & 0xffffu, s2 = adler >> 16;
    while (size >= chunk) {
        const std::size_t chunks = std::min(size / chunk, block_chunks);
        std::uint32_t sum[chunk] = {}, acc[chunk] = {};
        for (std::size_t j = 0; j < chunks; ++j) {
            for (std::size_t k = 0; k < chunk; ++k) {
                sum[k] += data[j * chunk + k];
                acc[k] += sum[k];
            }
        }
        std::uint64_t total = 0, weighted = 0, lanes = 0;
        for (std::size_t k = 0; k < chunk; ++k) {
            total += sum[k];
            weighted += std::uint64_t(k) * sum[k];
            lanes += acc[k];
        }
        // Every byte's weight 32 (n - j) - k is >= 1, so the difference is never negative.
        s2 = (s2 + chunk * chunks * s1 + chunk * lanes - weighted) % mod;
        s1 = (s1 + total) % mod;
        data += chunks * chunk;
        size -= chunks * chunk;
    }
    for (; size > 0; --size) {
        s1 += *data++;
        s2 += s1;
    }
    return std::uint32_t((s2 % mod) << 16 | (s1 % mod));
}

namespace {

/// Bytes a raw deflate stream of `n` bytes can take at most, at any level and strategy (zlib's
/// deflateBound when it cannot assume the default parameters), plus a little slack.
std::size_t deflate_bound(std::size_t n) { return n + ((n + 7) >> 3) + ((n + 63) >> 6) + 5 + 16; }

/// Bytes set aside for zlib's own state: deflateInit2 at windowBits 15, memLevel 8 asks for the
/// state (about 6 KB), a 64 KiB window, 64 KiB of hash chains, a 64 KiB hash table and a 64 KiB
/// pending buffer. More than that comes from malloc.
constexpr std::size_t zlib_bytes = std::size_t(320) << 10;

constexpr std::size_t round64(std::size_t n) { return (n + 63) / 64 * 64; }

/// One compressing thread: a deflate stream reset for every band, its state and the band's
/// buffers carved from one block of frame memory (core/frame_memory.h: one huge page instead
/// of a first-touch fault per 4 KiB page, which costs several microseconds in this VM; and the
/// same block again for the next encode), reused across bands.
class BandEncoder {
public:
    /// `copy_rows`: the rows come from a callback and need a buffer of their own.
    BandEncoder(int width, bool copy_rows) : stride_(std::size_t(width) * 3) {
        const std::size_t band_rows = std::size_t(png_band_rows(width));
        const std::size_t rgb = copy_rows ? round64(band_rows * stride_) : 0;
        const std::size_t filtered = round64(band_rows * (stride_ + 1));
        out_size_ = deflate_bound(filtered);
        arena_size_ = zlib_bytes + rgb + filtered + out_size_;
        arena_ = static_cast<std::uint8_t*>(frame_allocate(arena_size_));
        rgb_ = copy_rows ? arena_ + zlib_bytes : nullptr;
        filtered_ = arena_ + zlib_bytes + rgb;
        out_ = filtered_ + filtered;
        z_.zalloc = &BandEncoder::zalloc;
        z_.zfree = &BandEncoder::zfree;
        z_.opaque = this;
        // Level 1, Z_RLE (matches of distance 1 only: after the Sub filter a render's runs are
        // what there is to find), raw deflate (windowBits -15: the zlib header is written once for
        // all bands). Z_RLE measured faster and smaller than level 1's hash chains on renders.
        if (deflateInit2(&z_, 1, Z_DEFLATED, -15, 8, Z_RLE) != Z_OK) {
            frame_release(arena_, arena_size_);
            throw std::bad_alloc();
        }
    }
    BandEncoder(const BandEncoder&) = delete;
    BandEncoder& operator=(const BandEncoder&) = delete;
    ~BandEncoder() {
        deflateEnd(&z_);
        frame_release(arena_, arena_size_);
    }

    /// The band's rows, each a filter-type byte (1 = Sub: each byte minus the byte 3 to its
    /// left) and the filtered row; Sub suits renders (smooth gradients) and costs one
    /// subtraction a byte. Every band but the last ends with a sync flush. `rgb`: the band's
    /// rows, or null to take them from `rows` (an encoder made with copy_rows).
    Band encode(const std::uint8_t* rgb, const Rgb8Rows* rows, int row0, int count, bool last) {
        if (rgb == nullptr) {
            (*rows)(row0, count, rgb_);
            rgb = rgb_;
        }
        const std::size_t size = std::size_t(count) * (stride_ + 1);
        for (int r = 0; r < count; ++r) {
            const std::uint8_t* in = rgb + std::size_t(r) * stride_;
            std::uint8_t* out = filtered_ + std::size_t(r) * (stride_ + 1);
            out[0] = 1;
            sub_filter(out + 1, in, stride_);
        }
        Band band;
        band.raw_size = uLong(size);
        band.adler = adler32_update(1, filtered_, size);
        if (deflateReset(&z_) != Z_OK) throw std::runtime_error("PNG: deflate failed");
        z_.next_in = filtered_;
        z_.avail_in = uInt(size);
        z_.next_out = out_;
        z_.avail_out = uInt(out_size_);
        const int status = deflate(&z_, last ? Z_FINISH : Z_SYNC_FLUSH);
        const bool complete = last ? status == Z_STREAM_END : (status == Z_OK && z_.avail_in == 0);
        if (!complete) throw std::runtime_error("PNG: deflate failed");
        band.deflated.assign(out_, out_ + (out_size_ - z_.avail_out));
        return band;
    }

private:
    /// zlib's allocations, from the front of the arena while it lasts, then from malloc.
    static voidpf zalloc(voidpf self, uInt items, uInt size) {
        auto* e = static_cast<BandEncoder*>(self);
        const std::size_t bytes = round64(std::size_t(items) * size);
        if (e->zlib_used_ + bytes <= zlib_bytes) {
            void* p = e->arena_ + e->zlib_used_;
            e->zlib_used_ += bytes;
            return p;
        }
        return std::malloc(std::size_t(items) * size);
    }
    static void zfree(voidpf self, voidpf p) {
        auto* e = static_cast<BandEncoder*>(self);
        const auto* b = static_cast<const std::uint8_t*>(p);
        if (b < e->arena_ || b >= e->arena_ + zlib_bytes) std::free(p);
    }

    std::size_t stride_;
    std::size_t out_size_ = 0, arena_size_ = 0, zlib_used_ = 0;
    std::uint8_t* arena_ = nullptr;
    std::uint8_t *rgb_ = nullptr, *filtered_ = nullptr, *out_ = nullptr;
    z_stream z_{};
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

/// Appends the zlib stream to `out` as IDAT chunks of at most 1 GiB each (a chunk's length field
/// is limited to 2^31 - 1), piece by piece, so the stream is never assembled apart from the file.
class IdatChunks {
public:
    explicit IdatChunks(Bytes& out) : out_(out) {}
    void append(const std::uint8_t* data, std::size_t size) {
        while (size > 0) {
            if (!open_) start();
            const std::size_t take = std::min(size, max_idat - (out_.size() - data_at_));
            out_.insert(out_.end(), data, data + take);
            data += take;
            size -= take;
            if (out_.size() - data_at_ == max_idat) finish();
        }
    }
    /// Ends the last chunk.
    void finish() {
        if (!open_) return;
        const std::size_t length = out_.size() - data_at_;
        for (int k = 0; k < 4; ++k) out_[data_at_ - 8 + std::size_t(k)] = std::uint8_t(length >> (24 - 8 * k));
        put_u32(out_, std::uint32_t(crc32(0, out_.data() + data_at_ - 4, uInt(length + 4))));
        open_ = false;
    }

private:
    static constexpr std::size_t max_idat = std::size_t(1) << 30;
    void start() {
        put_u32(out_, 0);  // the length, written by finish()
        out_.insert(out_.end(), {'I', 'D', 'A', 'T'});
        data_at_ = out_.size();
        open_ = true;
    }
    Bytes& out_;
    std::size_t data_at_ = 0;
    bool open_ = false;
};

/// encode_png_rows of the rows at `rgb` (width * 3 bytes each, top to bottom), or when `rgb` is
/// null of those `rows` fills in.
Bytes encode_bands(int width, int height, const std::uint8_t* rgb, const Rgb8Rows* rows, int threads) {
    const int band_count = png_bands(width, height);
    const std::size_t stride = std::size_t(width) * 3;
    std::vector<Band> bands(static_cast<std::size_t>(band_count));
    std::atomic<int> next{0};
    std::exception_ptr failure;
    std::mutex failure_lock;
    const auto work = [&] {
        try {
            BandEncoder encoder(width, rgb == nullptr);
            for (int b = next++; b < band_count; b = next++) {
                const int row0 = png_band_start(height, band_count, b);
                bands[std::size_t(b)] =
                    encoder.encode(rgb == nullptr ? nullptr : rgb + std::size_t(row0) * stride, rows, row0,
                                   png_band_start(height, band_count, b + 1) - row0, b == band_count - 1);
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
    Bytes out{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    out.reserve(deflated + 6 + 64 + 12 * (deflated >> 30));
    Bytes ihdr;
    put_u32(ihdr, std::uint32_t(width));
    put_u32(ihdr, std::uint32_t(height));
    ihdr.insert(ihdr.end(), {8, 2, 0, 0, 0});  // 8 bits, truecolour, deflate, adaptive filtering, no interlace
    put_chunk(out, "IHDR", ihdr.data(), ihdr.size());
    IdatChunks idat(out);
    const std::uint8_t zlib_header[2] = {0x78, 0x01};  // deflate, 32 KiB window, fastest-level hint (FCHECK so 0x7801 % 31 == 0)
    idat.append(zlib_header, 2);
    uLong adler = 1;
    for (const Band& band : bands) {
        idat.append(band.deflated.data(), band.deflated.size());
        adler = adler32_combine(adler, band.adler, z_off_t(band.raw_size));
    }
    const std::uint8_t trailer[4] = {std::uint8_t(adler >> 24), std::uint8_t(adler >> 16), std::uint8_t(adler >> 8),
                                     std::uint8_t(adler)};
    idat.append(trailer, 4);
    idat.finish();
    put_chunk(out, "IEND", nullptr, 0);
    return out;
}

}  // namespace

int png_band_rows(int width) {
    const std::size_t row = std::size_t(width) * 3 + 1;  // the filter-type byte and the row
    return int(std::clamp<std::size_t>(max_band_bytes / row, 1, max_band_rows));
}

int png_bands(int width, int height) {
    const int rows = png_band_rows(width);
    int bands = (height + rows - 1) / rows;
    if (bands > 1 && bands % 2 != 0) ++bands;
    return std::max(bands, 1);
}

int png_band_start(int height, int bands, int band) {
    return int(std::int64_t(band) * height / bands);
}

Bytes encode_png_rows(int width, int height, const Rgb8Rows& rows, int threads) {
    return encode_bands(width, height, nullptr, &rows, threads);
}

Bytes encode_png_rgb8(const std::uint8_t* rgb, int width, int height, int threads) {
    if (rgb == nullptr) throw std::invalid_argument("encode_png_rgb8: no pixels");
    return encode_bands(width, height, rgb, nullptr, threads);
}

}  // namespace rt
