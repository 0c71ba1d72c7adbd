// Images: linear float RGB film output, tonemapping to 8 bits, PNG/PPM/HDR writers and readers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include "core/frame_memory.h"
#include "core/tonemap.h"

namespace rt {

/// The allocator of a frame's pixel buffers: memory from core/frame_memory.h (huge pages from
/// 256 KiB up, freed blocks kept for the next frame), and a value-initialisation that does
/// nothing: `resize(n)` and `vector(n)` leave the new elements unset (assign(n, v) and initializer
/// lists still set them). Pixel buffers are written in full by whoever makes them, so a frame's
/// buffer is first touched by the threads that fill it, in parallel, instead of being zeroed by
/// one thread first (docs/benchmarks.md, "frames, session 5").
template <class T>
struct DefaultInitAllocator {
    using value_type = T;
    template <class U>
    struct rebind {
        using other = DefaultInitAllocator<U>;
    };
    DefaultInitAllocator() = default;
    template <class U>
    DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}
    [[nodiscard]] T* allocate(std::size_t n) {
        if (n > std::size_t(-1) / sizeof(T)) throw std::bad_alloc();
        static_assert(alignof(T) <= 64);
        return static_cast<T*>(frame_allocate(n * sizeof(T)));
    }
    void deallocate(T* p, std::size_t n) noexcept { frame_release(p, n * sizeof(T)); }
    /// Default-initialises (a no-op for float and bytes) where std::allocator would zero.
    template <class U>
    void construct(U* p) noexcept {
        ::new (static_cast<void*>(p)) U;
    }
    template <class U, class... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
    template <class U>
    bool operator==(const DefaultInitAllocator<U>&) const noexcept { return true; }
};

/// Pixel storage: frame memory (core/frame_memory.h), not zeroed by resize()
/// (DefaultInitAllocator): every value must be written before it is read.
using PixelVector = std::vector<float, DefaultInitAllocator<float>>;

/// Linear RGB, row-major, pixel (0,0) top-left, 3 floats per pixel.
struct Image {
    int width = 0, height = 0;
    PixelVector rgb;
};

/// 8-bit RGB: round(255 * clamp(c, 0, 1)) per channel, after the sRGB curve when `tonemap` is srgb.
/// Computed through an exact table (image/tonemap.cpp), about 1 ns a channel.
[[nodiscard]] std::vector<std::uint8_t> to_8bit(const Image& image, Tonemap tonemap);

/// to_8bit of `count` channels from `rgb` into `out` (count bytes): the same table, no allocation.
void to_8bit(const float* rgb, std::size_t count, Tonemap tonemap, std::uint8_t* out);

/// One channel by the definition above, in double with std::pow: what to_8bit must equal.
[[nodiscard]] std::uint8_t tonemap_byte(float c, Tonemap tonemap);

/// `image` encoded as PNG, PPM (P6), Radiance HDR or OpenEXR (both linear float), chosen by the
/// extension of `path` (.png, .ppm, .hdr, .exr; case-insensitive), ready to stage in an OutputSet
/// (image/atomic_file.h). Throws rt::Error(exit code 2) for an unknown extension, (1) for an
/// empty or inconsistent image.
[[nodiscard]] std::vector<std::uint8_t> encode_image(const std::string& path, const Image& image, Tonemap tonemap);

class OutputSet;

/// True when `path` names a format written from 8-bit pixels (.png, .ppm), so an 8-bit image
/// made while rendering (RenderOptions::rgb8, render/renderer.h) can be written as it is.
/// Throws rt::Error(2) for an unknown extension.
[[nodiscard]] bool is_8bit_format(const std::string& path);

/// Stages in `outputs` the PNG or PPM file of `rgb8`, `width` x `height` 8-bit RGB pixels, row-major
/// (the bytes encode_image writes for an image whose to_8bit is `rgb8`). A PPM is written straight
/// from `rgb8`, with no copy. Throws rt::Error(1) for an empty image or one that cannot be written,
/// (2) for a path that is not .png or .ppm. A PNG is compressed on at most `threads` threads (0: one
/// per hardware thread); the bytes do not depend on it.
void stage_image_rgb8(OutputSet& outputs, const std::string& path, int width, int height, const std::uint8_t* rgb8,
                      int threads = 0);

/// Writes `image` alone to `path` (encode_image, then write_file_atomically): on failure no file
/// appears and an existing one is untouched. Throws rt::Error(1) when writing fails, (2) for an
/// unknown extension.
void write_image(const std::string& path, const Image& image, Tonemap tonemap);

/// Checks, before any render time is spent, that `path` has a known extension (else
/// rt::Error(2)) and can be written (check_destination: rt::Error(2) for a destination that is
/// not a regular file, (1) for a missing or unwritable folder).
void check_output_path(const std::string& path);

/// Reads a PNG, PPM (P6) or HDR file. 8-bit formats come back as c/255; HDR as stored.
/// `is_hdr` tells which. Throws rt::Error(exit code 2) naming the file when it can't.
[[nodiscard]] Image read_image(const std::string& path, bool* is_hdr = nullptr);
/// read_image on the bytes of a file already in memory; `name` stands for the file in messages.
[[nodiscard]] Image decode_image(const std::string& bytes, const std::string& name, bool* is_hdr = nullptr);

/// What `raylanes diff` prints.
struct ImageDiff {
    long long differing_pixels = 0;  ///< pixels with any channel different
    double max_diff = 0;             ///< largest channel difference, in 8-bit units (0..255) for LDR, linear for HDR
    double psnr_db = 0;              ///< infinity when identical
};

/// Compares two images of the same size (throws rt::Error(2) if sizes differ).
/// Both 8-bit: differences in 8-bit steps; otherwise on the linear floats.
[[nodiscard]] ImageDiff diff_images(const Image& a, const Image& b, bool hdr);

}  // namespace rt
