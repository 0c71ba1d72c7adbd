// Memory for the large arrays a BVH build writes: huge-page hints, and frame memory that is reused.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <new>

#include "core/frame_memory.h"

namespace rt {

/// Asks the kernel for huge pages under a large buffer about to be written (Linux): a build
/// writes tens of MB of fresh memory, and faulting it in 4 KB at a time was a tenth of the build.
inline void prefer_huge_pages(void* data, std::size_t bytes) {
#if defined(MADV_HUGEPAGE)
    constexpr std::uintptr_t huge = std::uintptr_t(2) << 20;
    const std::uintptr_t begin = (std::uintptr_t(data) + huge - 1) & ~(huge - 1);
    const std::uintptr_t end = (std::uintptr_t(data) + bytes) & ~(huge - 1);
    if (end > begin) (void)madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
    (void)data;
    (void)bytes;
#endif
}

/// The byte size of `n` objects of T; throws std::bad_alloc where it would overflow.
template <class T>
[[nodiscard]] std::size_t bytes_of(std::size_t n) {
    if (n > std::size_t(-1) / sizeof(T)) throw std::bad_alloc();
    return n * sizeof(T);
}

/// The allocator of a tree's node arrays: frame memory (core/frame_memory.h: huge pages from
/// 256 KiB up, and freed blocks kept for the next user), so that a build that follows another
/// (or a frame that follows a build) finds its pages already faulted in (docs/benchmarks.md,
/// "BVH build, session 10").
template <class T>
struct BuildAllocator {
    using value_type = T;
    BuildAllocator() = default;
    template <class U>
    BuildAllocator(const BuildAllocator<U>&) noexcept {}
    [[nodiscard]] T* allocate(std::size_t n) {
        static_assert(alignof(T) <= 64);
        return static_cast<T*>(frame_allocate(bytes_of<T>(n)));
    }
    void deallocate(T* p, std::size_t n) noexcept { frame_release(p, n * sizeof(T)); }
    template <class U>
    bool operator==(const BuildAllocator<U>&) const noexcept { return true; }
};

/// A build's scratch array of `n` T in frame memory (as BuildAllocator), its contents unspecified:
/// T must be an implicit-lifetime type, and every element is written before it is read.
template <class T>
class FrameArray {
public:
    explicit FrameArray(std::size_t n) : n_(n), p_(BuildAllocator<T>().allocate(n)) {}
    ~FrameArray() { BuildAllocator<T>().deallocate(p_, n_); }
    FrameArray(const FrameArray&) = delete;
    FrameArray& operator=(const FrameArray&) = delete;

    [[nodiscard]] T* get() const { return p_; }
    [[nodiscard]] T& operator[](std::size_t i) const { return p_[i]; }

private:
    std::size_t n_;
    T* p_;
};

}  // namespace rt
