// Aligned SoA storage: arrays on 64-byte boundaries, padded so the widest packet never reads past the end.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>

namespace rt::simd {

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
        void* p = std::aligned_alloc(64, capacity_ * sizeof(T));
        if (p == nullptr) throw std::bad_alloc();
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
