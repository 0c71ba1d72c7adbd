// Memory hints for the large arrays a BVH build writes once.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>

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

}  // namespace rt
