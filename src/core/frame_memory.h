// Memory for a frame's large buffers (images, 8-bit pixels, the PNG encoder's work space): huge
// pages from 256 KiB up, and the last few blocks freed kept for the next frame (docs/benchmarks.md,
// "Small frames and two threads, session 9").
#pragma once

#include <cstddef>
#include <cstdlib>
#include <mutex>
#include <new>
#include <vector>

#include "simd/aligned.h"

namespace rt {

/// Blocks from this size up are rounded up to whole 2 MiB huge pages and kept when freed.
inline constexpr std::size_t frame_block_min = std::size_t(256) << 10;

/// How many freed large blocks are kept for reuse, at most, and how many bytes they may hold.
inline constexpr int frame_blocks_kept = 4;
inline constexpr std::size_t frame_bytes_kept = std::size_t(256) << 20;

namespace frame_memory_detail {

struct Block {
    void* p = nullptr;
    std::size_t size = 0;
};

/// The kept blocks, oldest first. Never destroyed: a static image freed during exit still finds it.
/// Inline, so a module (raylanes_mpi.so) that frees a frame's image has a pool of its own.
struct Kept {
    std::mutex lock;
    Block blocks[frame_blocks_kept];
    int count = 0;
    std::size_t bytes = 0;

    /// Removes block i, keeping the order of the others.
    Block take(int i) {
        const Block b = blocks[i];
        for (int k = i + 1; k < count; ++k) blocks[k - 1] = blocks[k];
        --count;
        bytes -= b.size;
        return b;
    }
};

inline Kept& kept() {
    static Kept* k = new Kept;
    return *k;
}

}  // namespace frame_memory_detail

/// The size a request of `bytes` is given: `bytes` below frame_block_min, else rounded up to a
/// multiple of 2 MiB.
[[nodiscard]] inline std::size_t frame_block_size(std::size_t bytes) {
    if (bytes < frame_block_min) return bytes;
    if (bytes > (std::size_t(1) << 48)) return bytes;  // allocate_aligned refuses it
    return (bytes + simd::huge_page - 1) / simd::huge_page * simd::huge_page;
}

/// `bytes` of memory, 64-byte aligned, its contents unspecified. From frame_block_min up: on
/// 2 MiB boundaries and advised for transparent huge pages (simd/aligned.h), and taken from the
/// blocks frame_release kept when one is large enough, so a frame that follows another of the
/// same size finds its pages already there. Throws std::bad_alloc.
[[nodiscard]] inline void* frame_allocate(std::size_t bytes) {
    const std::size_t size = frame_block_size(bytes);
    if (size < frame_block_min) return simd::allocate_aligned(size, 64);
    {
        frame_memory_detail::Kept& k = frame_memory_detail::kept();
        const std::lock_guard<std::mutex> hold(k.lock);
        // The smallest kept block that fits: a frame of the same size gets its own block back.
        int best = -1;
        for (int i = 0; i < k.count; ++i)
            if (k.blocks[i].size >= size && (best < 0 || k.blocks[i].size < k.blocks[best].size)) best = i;
        if (best >= 0) return k.take(best).p;
    }
    return simd::allocate_aligned(size, 64);  // >= 2 MiB: on huge pages (simd/aligned.h)
}

/// Gives back what frame_allocate(bytes) returned (null is ignored). A large block is kept (up to
/// frame_blocks_kept blocks and frame_bytes_kept bytes; the oldest is freed to make room).
inline void frame_release(void* p, std::size_t bytes) noexcept {
    if (p == nullptr) return;
    const std::size_t size = frame_block_size(bytes);
    if (size < frame_block_min || size > frame_bytes_kept) {
        std::free(p);
        return;
    }
    frame_memory_detail::Block evicted[frame_blocks_kept];
    int evictions = 0;
    {
        frame_memory_detail::Kept& k = frame_memory_detail::kept();
        const std::lock_guard<std::mutex> hold(k.lock);
        while (k.count > 0 && (k.count == frame_blocks_kept || k.bytes + size > frame_bytes_kept))
            evicted[evictions++] = k.take(0);
        k.blocks[k.count++] = frame_memory_detail::Block{p, size};
        k.bytes += size;
    }
    for (int i = 0; i < evictions; ++i) std::free(evicted[i].p);
}

/// How many freed blocks are kept now (for tests).
[[nodiscard]] inline int frame_blocks_held() {
    frame_memory_detail::Kept& k = frame_memory_detail::kept();
    const std::lock_guard<std::mutex> hold(k.lock);
    return k.count;
}

/// Many small arrays that live as long as their owner (a thread's wavefront queues) carved from
/// frame blocks: one 2 MiB block, on a huge page, holds what would otherwise be ~100 fresh 4 KiB
/// pages, each a first-touch fault (docs/benchmarks.md, "Wavefront memory, session 9, round 2").
/// Nothing is given back before the arena is destroyed, which releases its blocks to the kept
/// ones (frame_release), so a thread made for the next frame finds them there.
class FrameArena {
public:
    /// The size of a block, unless one request needs more.
    static constexpr std::size_t block_bytes = simd::huge_page;

    FrameArena() = default;
    FrameArena(const FrameArena&) = delete;
    FrameArena& operator=(const FrameArena&) = delete;
    ~FrameArena() {
        for (const frame_memory_detail::Block& b : blocks_) frame_release(b.p, b.size);
    }

    /// `bytes` of memory, 64-byte aligned, its contents unspecified, valid until the arena is
    /// destroyed. A request that does not fit the current block's rest opens a new block (the
    /// rest is not used again). Throws std::bad_alloc.
    [[nodiscard]] void* take(std::size_t bytes) {
        if (bytes > (std::size_t(1) << 48)) throw std::bad_alloc();
        bytes = (bytes + 63) / 64 * 64;
        if (bytes > left_) {
            const std::size_t size = bytes > block_bytes ? frame_block_size(bytes) : block_bytes;
            blocks_.reserve(blocks_.size() + 1);  // before the allocation: no block is lost to a throw
            void* p = frame_allocate(size);
            blocks_.push_back(frame_memory_detail::Block{p, size});
            next_ = static_cast<char*>(p);
            left_ = size;
        }
        void* p = next_;
        next_ += bytes;
        left_ -= bytes;
        return p;
    }

    /// How many blocks the arena holds (for tests).
    [[nodiscard]] std::size_t blocks() const { return blocks_.size(); }

private:
    std::vector<frame_memory_detail::Block> blocks_;
    char* next_ = nullptr;
    std::size_t left_ = 0;
};

}  // namespace rt
