// Aligned SoA storage: arrays on 64-byte boundaries, padded so the widest packet never reads past the end.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>

namespace rt::simd {

/// Allocations from this size up are placed on 2 MiB boundaries and advised for transparent huge
/// pages (Linux madvise(MADV_HUGEPAGE); THP's "madvise" mode, Debian's default, only gives huge
/// pages where asked). Each first touch of a 4 KiB page is a fault: in the VMs we measure on, a
/// fresh 9 MB image cost 65-93 ms of faults before a single pixel was written, 8-10 ms on huge
/// pages (docs/benchmarks.md, "Fixed costs of a frame").
inline constexpr std::size_t huge_page = std::size_t(2) << 20;

/// `bytes` of memory aligned to `alignment` (a power of two, at most 4096), huge-page backed
/// when large (see huge_page); release with std::free. Throws std::bad_alloc.
[[nodiscard]] inline void* allocate_aligned(std::size_t bytes, std::size_t alignment) {
    if (bytes > (std::size_t(1) << 48)) throw std::bad_alloc();  // more than any machine has
    const bool large = bytes >= huge_page;
    const std::size_t align = large ? huge_page : alignment;
    const std::size_t rounded = (bytes + align - 1) / align * align;  // aligned_alloc wants a multiple
    void* p = std::aligned_alloc(align, rounded);
    if (p == nullptr) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
    if (large) (void)madvise(p, rounded, MADV_HUGEPAGE);  // advice only: without THP, plain pages
#endif
    return p;
}

/// Lanes of the widest ISA built (AVX-512: 16 floats); every SoA array is padded to a
/// multiple of it, plus one packet of slack for compaction's full-width stores.
inline constexpr int max_lanes = 16;

/// Rounds n up to a multiple of max_lanes.
[[nodiscard]] constexpr std::size_t padded(std::size_t n) {
    return (n + max_lanes - 1) / max_lanes * max_lanes;
}

/// A fixed-capacity, zero-initialised, 64-byte-aligned array of trivially copyable T.
template <class T>
class AlignedArray {
public:
    AlignedArray() = default;
    explicit AlignedArray(std::size_t capacity) { reset(capacity); }

    /// Reallocates for `capacity` elements (padded, plus one packet of slack), all zero.
    void reset(std::size_t capacity) {
        capacity_ = padded(capacity) + max_lanes;
        void* p = allocate_aligned(capacity_ * sizeof(T), 64);
        std::memset(p, 0, capacity_ * sizeof(T));
        data_.reset(static_cast<T*>(p));
    }
    [[nodiscard]] T* data() { return data_.get(); }
    [[nodiscard]] const T* data() const { return data_.get(); }
    [[nodiscard]] T& operator[](std::size_t i) { return data_.get()[i]; }
    [[nodiscard]] const T& operator[](std::size_t i) const { return data_.get()[i]; }
    [[nodiscard]] std::size_t capacity() const { return capacity_; }

private:
    struct Free {
        void operator()(T* p) const { std::free(p); }
    };
    std::unique_ptr<T, Free> data_;
    std::size_t capacity_ = 0;
};

}  // namespace rt::simd
