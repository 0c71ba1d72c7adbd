// Tonemapping: linear float film to 8-bit RGB, by clamping or by the sRGB transfer curve (IEC 61966-2-1).
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>

#include "image/image.h"

namespace rt {

namespace {

/// One channel: NaN -> 0, clamp to [0, 1], the sRGB curve when asked, then round(255 v).
/// In double with std::pow, so the output is the same on every build: this is output, not a kernel.
/// It is the definition; `ByteTable` computes the same function faster.
std::uint8_t to_byte(float c, Tonemap tonemap) {
    double v = std::isnan(c) ? 0.0 : std::clamp(static_cast<double>(c), 0.0, 1.0);
    if (tonemap == Tonemap::srgb) v = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
    return static_cast<std::uint8_t>(std::lround(255.0 * v));
}

/// to_byte as a table over float bit patterns. to_byte is a non-decreasing step function of c on
/// [0, 1], so it is fixed by its 255 thresholds: the smallest float giving each byte k >= 1.
/// The floats of [0, 1] are split into buckets of 2^12 consecutive bit patterns (at most 2.4e-4
/// wide, while thresholds are at least ~1e-3 apart), so a bucket holds at most one threshold:
/// byte = the bucket's first byte, plus one if c reaches the next threshold. Exact by construction
/// for a non-decreasing to_byte; tests/image_test.cpp checks it against to_byte around every threshold.
class ByteTable {
public:
    explicit ByteTable(Tonemap tonemap) {
        constexpr std::uint32_t one = 0x3f800000u;  // bits of 1.0f
        for (int k = 1; k < 256; ++k) {
            std::uint32_t lo = 0, hi = one;  // to_byte(lo) < k <= to_byte(hi)
            while (hi - lo > 1) {
                const std::uint32_t mid = lo + (hi - lo) / 2;
                (to_byte(std::bit_cast<float>(mid), tonemap) >= k ? hi : lo) = mid;
            }
            threshold_[std::size_t(k)] = hi;
        }
        threshold_[256] = std::numeric_limits<std::uint32_t>::max();
        // first_[b] = the largest k with threshold_[k] <= the bucket's first bits: the thresholds
        // rise with k, so byte k fills the buckets from the one its threshold starts in up to the
        // next threshold's (one pass of fills, not a compare per bucket).
        std::uint32_t from = 0;
        for (int k = 0; k < 256; ++k) {
            const std::uint32_t to =
                k == 255 ? buckets : std::min(buckets, (threshold_[std::size_t(k) + 1] + (1u << shift) - 1) >> shift);
            if (to > from) std::fill(first_.begin() + from, first_.begin() + to, std::uint8_t(k));
            from = std::max(from, to);
        }
    }

    /// The bytes of `count` channels from `rgb` into `out`. Branch-free: zero, negative floats and
    /// NaN take the bits of 0.0 (byte 0), everything from 1.0 up (and +inf) the bits of 1.0 (255).
    /// The tables are read through local pointers and `out` is restrict: byte stores may alias
    /// anything, and without that GCC reloaded the loop's pointers from the stack every channel.
    void convert(const float* rgb, std::size_t count, std::uint8_t* __restrict out) const {
        const std::uint8_t* const first = first_.data();
        const std::uint32_t* const threshold = threshold_.data();
        for (std::size_t i = 0; i < count; ++i) {
            const std::uint32_t u = std::bit_cast<std::uint32_t>(rgb[i]);
            // 1 <= u <= bits of +inf: a positive float (denormals included); else 0.
            const std::uint32_t bits = u - 1u < 0x7f800000u ? std::min(u, 0x3f800000u) : 0u;
            const std::uint8_t k = first[bits >> shift];
            out[i] = std::uint8_t(k + (bits >= threshold[std::size_t(k) + 1]));
        }
    }

private:
    static constexpr int shift = 12;
    static constexpr std::uint32_t buckets = (0x3f800000u >> shift) + 1;
    std::array<std::uint32_t, 257> threshold_{};  ///< [k]: smallest bits with byte >= k (k = 1..255)
    std::array<std::uint8_t, buckets> first_{};   ///< byte of the first float of each bucket
};

/// Each table is built on first use: a process writes one tonemap, and building the other cost
/// it about half of the tables' instructions (docs/benchmarks.md, "Fixed costs").
const ByteTable& table(Tonemap tonemap) {
    if (tonemap == Tonemap::srgb) {
        static const std::unique_ptr<ByteTable> srgb = std::make_unique<ByteTable>(Tonemap::srgb);
        return *srgb;
    }
    static const std::unique_ptr<ByteTable> clamp = std::make_unique<ByteTable>(Tonemap::clamp);
    return *clamp;
}

}  // namespace

std::uint8_t tonemap_byte(float c, Tonemap tonemap) { return to_byte(c, tonemap); }

void to_8bit(const float* rgb, std::size_t count, Tonemap tonemap, std::uint8_t* out) {
    table(tonemap).convert(rgb, count, out);
}

std::vector<std::uint8_t> to_8bit(const Image& image, Tonemap tonemap) {
    std::vector<std::uint8_t> out(image.rgb.size());
    to_8bit(image.rgb.data(), image.rgb.size(), tonemap, out.data());
    return out;
}

}  // namespace rt
