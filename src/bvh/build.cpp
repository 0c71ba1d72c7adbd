// Binned SAH build of the scene BVH (Wald 2007), in place over packed primitive boxes; an exact
// sweep at small nodes; the top subtrees in parallel.
#include "bvh/bvh.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <utility>

#include "bvh/memory.h"
#include "core/parallel.h"
#include "core/text.h"
#include "simd/lanes.h"

namespace rt {
namespace {

constexpr float inf = std::numeric_limits<float>::infinity();

/// SIMD: a row of a box is x, y, z and a pad lane, one SSE register (baseline x86-64), so that
/// growing a box is one minps and one maxps. The pad lane means nothing.
using Row = simd::Batch<xsimd::sse2>;

/// `simd::fast_min(x, acc)` is `x < acc ? x : acc`, which is `std::min(acc, x)` bit for bit (NaN
/// and signed zeros included): the operand order keeps the tree identical to the scalar build.
[[nodiscard]] inline Row grown_lo(const Row& acc, const Row& x) { return simd::fast_min(x, acc); }
[[nodiscard]] inline Row grown_hi(const Row& acc, const Row& x) { return simd::fast_max(x, acc); }

/// The lanes x, y, z of a row kept, the pad lane zeroed.
[[nodiscard]] inline Row xyz(const Row& r) {
    alignas(16) static constexpr std::int32_t keep[4] = {-1, -1, -1, 0};
    return r & simd::as_float(simd::Int<Row>::load_aligned(keep));
}

struct Box {
    alignas(16) float lo[4] = {inf, inf, inf, inf};
    alignas(16) float hi[4] = {-inf, -inf, -inf, -inf};

    void grow(const Row& l, const Row& h) {
        grown_lo(Row::load_aligned(lo), l).store_aligned(lo);
        grown_hi(Row::load_aligned(hi), h).store_aligned(hi);
    }
    void grow(const Box& b) { grow(Row::load_aligned(b.lo), Row::load_aligned(b.hi)); }
    void grow(const Row& p) { grow(p, p); }
    /// Half the surface area of the box scaled by `s`, in float, for comparing splits of one node
    /// (`s` keeps huge and tiny scenes away from overflow and underflow); 0 for an empty box.
    /// SIMD: the extents d = (x, y, z, 0) at once, d * (y, z, x, 0) = (xy, yz, zx, 0), then
    /// (xy + yz) + zx: the products and sums of `rt::half_area`, in its order, so the same bits.
    /// The pad lanes are cleared first (their difference could be a denormal).
    [[nodiscard]] float half_area(float s) const {
        if (!(hi[0] >= lo[0])) return 0;
        const Row d = (xyz(Row::load_aligned(hi)) - xyz(Row::load_aligned(lo))) * Row(s);
        const __m128 p = d * xsimd::swizzle(d, xsimd::batch_constant<xsimd::batch<std::uint32_t, xsimd::sse2>, 1, 2, 0, 3>());
        return _mm_cvtss_f32(_mm_add_ss(_mm_add_ss(p, _mm_shuffle_ps(p, p, 1)), _mm_movehl_ps(p, p)));
    }
};

/// Rows of boxes side by side, four at a time for `half_areas`: lo[k] and hi[k] are box k's rows
/// (pad lanes included, as `Box` holds them).
template <int N>
struct BoxRows {
    static_assert(N % 4 == 0);
    alignas(16) float lo[N][4];
    alignas(16) float hi[N][4];

    void set(int k, const Row& l, const Row& h) {
        l.store_aligned(lo[k]);
        h.store_aligned(hi[k]);
    }
    void set(int k, const Box& b) { set(k, Row::load_aligned(b.lo), Row::load_aligned(b.hi)); }
    [[nodiscard]] Box box(int k) const {
        Box b;
        Row::load_aligned(lo[k]).store_aligned(b.lo);
        Row::load_aligned(hi[k]).store_aligned(b.hi);
        return b;
    }
    /// Copies box n - 1 into the slots up to the next multiple of 4, so `half_areas` reads only
    /// boxes that were set.
    void pad(int n) {
        for (int k = n; k % 4 != 0; ++k) {
            Row::load_aligned(lo[n - 1]).store_aligned(lo[k]);
            Row::load_aligned(hi[n - 1]).store_aligned(hi[k]);
        }
    }
};

/// x, y and z of four rows in three rows (the transpose of rows a, b, c, d; their pad lanes dropped).
[[gnu::always_inline]] inline void transpose(const float (*r)[4], Row& x, Row& y, Row& z) {
    const Row a = Row::load_aligned(r[0]), b = Row::load_aligned(r[1]), c = Row::load_aligned(r[2]),
              d = Row::load_aligned(r[3]);
    const Row ab_lo = xsimd::zip_lo(a, b), cd_lo = xsimd::zip_lo(c, d);  // (ax bx ay by), (cx dx cy dy)
    const Row ab_hi = xsimd::zip_hi(a, b), cd_hi = xsimd::zip_hi(c, d);  // (az bz ap bp), (cz dz cp dp)
    x = _mm_movelh_ps(ab_lo, cd_lo);
    y = _mm_movehl_ps(cd_lo, ab_lo);
    z = _mm_movelh_ps(ab_hi, cd_hi);
}

/// `Box::half_area(s)` of boxes [0, n) of `rows` (padded to a multiple of 4) into out[0, n):
/// four boxes at once, each lane computing the products and sums of `Box::half_area` in its order
/// (d = (hi - lo) * s per axis, then (xy + yz) + zx; 0 where !(hi.x >= lo.x)), so the same bits.
template <int N>
[[gnu::always_inline]] inline void half_areas(const BoxRows<N>& rows, int n, float s, float* out) {
    const Row scale(s);
    for (int k = 0; k < n; k += 4) {
        Row lx, ly, lz, hx, hy, hz;
        transpose(rows.lo + k, lx, ly, lz);
        transpose(rows.hi + k, hx, hy, hz);
        const Row dx = (hx - lx) * scale, dy = (hy - ly) * scale, dz = (hz - lz) * scale;
        const Row area = (dx * dy + dy * dz) + dz * dx;
        simd::select(hx >= lx, area, Row(0.f)).store_aligned(out + k);
    }
}

/// std::nextafter(x, +inf) and (x, -inf) on every lane, bit for bit (checked on every float),
/// without the library call: a build pads millions of boxes.
/// The step is +1 on the bits of y >= 0 and -1 below 0: 1 | (sign bit spread by an arithmetic
/// shift), as y is never -0 (NaN lanes, where the sign means nothing, keep x).
[[nodiscard]] inline Row next_up(const Row& x) {
    const Row y = x + Row(0.f);  // -0 becomes +0, whose successor is the least denormal
    const __m128i bits = _mm_castps_si128(y);
    const __m128i step = _mm_or_si128(_mm_srai_epi32(bits, 31), _mm_set1_epi32(1));
    return simd::select(x < Row(inf), Row(_mm_castsi128_ps(_mm_add_epi32(bits, step))), x);  // NaN, +inf stay
}
[[nodiscard]] inline Row next_down(const Row& x) { return -next_up(-x); }

/// |x| on every lane, as std::fabs: the sign bit cleared.
[[nodiscard]] inline Row magnitude(const Row& x) {
    return simd::as_float(simd::as_int(x) & simd::Int<Row>(0x7fffffff));
}

/// Pads a primitive box outward: a relative margin for the rounding of the primitive tests
/// (grazing hits, points on edges) plus a few ulps of the coordinates. SIMD: the three axes at
/// once in the rows `lo` and `hi` (pad lanes meaningless), each lane computing what the scalar
/// formula does; `extent` is the largest of the box's three extents.
[[gnu::always_inline]] inline void pad_rows(Row& lo, Row& hi, float extent) {
    // fast_max(|hi|, |lo|) is std::max(|lo|, |hi|) bit for bit.
    const Row m = Row(1e-4f * extent) + Row(4e-7f) * simd::fast_max(magnitude(hi), magnitude(lo));
    lo = next_down(lo - m);
    hi = next_up(hi + m);
}

/// Added to a primitive id and to a bin to give the bits of `Ref::key` and `Ref::bin`: the bits of
/// the least normal float, so that neither is a denormal.
constexpr std::uint32_t key_bias = 0x00800000u;

/// One primitive as the build moves it (32 bytes, partitioned in place): its padded box, its id,
/// and its bin in the bins of the node that holds it (set when the node is binned). The id and
/// the bin sit in the pad lanes of the box's rows, so a row is one aligned load.
/// SIMD: the pad lanes hold no denormal (the id and the bin biased by `key_bias`), so
/// rows grow boxes and add up centroids as they are loaded, without masking the pad lane first:
/// a pad lane's result means nothing, and no lane pays for denormal arithmetic.
struct alignas(16) Ref {
    float lo[3];
    std::uint32_t key;  ///< id + key_bias: ordered as the ids
    float hi[3];
    std::uint32_t bin;  ///< bin + key_bias

    // SIMD: copies move the two rows as two 16-byte moves: the row loads that follow a swap or a
    // shift (partition, insertion sort) then forward from the stores instead of stalling on
    // several narrower ones.
    Ref() = default;
    Ref(const Ref& r) { *this = r; }
    Ref& operator=(const Ref& r) {
        Row::load_aligned(r.lo).store_aligned(lo);
        Row::load_aligned(r.hi).store_aligned(hi);
        return *this;
    }

    [[nodiscard]] std::int32_t id() const { return std::int32_t(key - key_bias); }
    [[nodiscard]] Row lo_row() const { return Row::load_aligned(lo); }
    [[nodiscard]] Row hi_row() const { return Row::load_aligned(hi); }
    /// Twice the centroid on `axis` (the build bins lo + hi, saving the halving).
    [[nodiscard]] float centre(int axis) const { return lo[axis] + hi[axis]; }
};
static_assert(sizeof(Ref) == 32);

/// A node's boxes: of its primitives, and of their (doubled) centroids.
struct Bounds {
    Box box, centres;
    void grow(const Row& l, const Row& h) {
        box.grow(l, h);
        centres.grow(l + h);
    }
    void grow(const Ref& r) { grow(r.lo_row(), r.hi_row()); }
    void grow(const Bounds& b) {
        box.grow(b.box);
        centres.grow(b.centres);
    }
};

Bounds bounds_of(const Ref* refs, std::int32_t begin, std::int32_t end) {
    Bounds b;
    for (std::int32_t i = begin; i < end; ++i) b.grow(refs[i]);
    return b;
}

int longest_axis(const Box& b) {
    int axis = 0;
    for (int a = 1; a < 3; ++a)
        if (b.hi[a] - b.lo[a] > b.hi[axis] - b.lo[axis]) axis = a;
    return axis;
}

/// Scale for `Box::half_area` over the subtree of `b`: 1 / its largest extent (1 if that fails).
float area_scale(const Box& b) {
    float extent = 0;
    for (int a = 0; a < 3; ++a) extent = std::max(extent, b.hi[a] - b.lo[a]);
    const float s = 1.f / extent;
    return s <= std::numeric_limits<float>::max() ? s : 1.f;
}

constexpr int max_bins = 32;
constexpr int max_leaf = 8;
constexpr std::int32_t small_node = 16;        // at most this many primitives: exact sweep, no bins
constexpr std::int32_t parallel_node = 65536;  // more than this: the two subtrees on two threads


/// Bins per binned node: fewer for smaller nodes, where the sweep over the bins, not the
/// binning of the primitives, is most of the cost.
int bins_for(std::int32_t count) { return count > 128 ? max_bins : 16; }

/// The bin of `r` among bins from `lo` (the least centroid) on `axis`: (c - lo) * scale >= 0.
/// As a 64-bit integer: the conversion gives the address offset without a sign extension.
std::ptrdiff_t bin_index(const Ref& r, int axis, float lo, float scale, float last) {
    return std::ptrdiff_t(std::min((r.centre(axis) - lo) * scale, last));
}

/// Bins of one node along its longest centroid axis: a centroid c goes to bin
/// int((c - lo) * scale), clamped to the last. A bin keeps the box, the centroid bounds and the
/// count of its primitives, so the two sides of a split know their bounds without a pass.
struct Binning {
    // The bins first: a bin's box is at the set's address + 32 k, with no offset to add.
    Box box[max_bins], centres[max_bins];
    std::int32_t n[max_bins] = {};
    int axis = 0, count = 0;
    float lo = 0, scale = 0, last = 0;

    /// Empties `bins` bins over the centroid range `b.centres`.
    void reset(const Bounds& b, int bins) {
        axis = longest_axis(b.centres);
        count = bins;
        lo = b.centres.lo[axis];
        scale = float(count) / (b.centres.hi[axis] - lo);
        last = float(count - 1);
        for (int k = 0; k < count; ++k) {
            box[k] = Box{};
            centres[k] = Box{};
            n[k] = 0;
        }
    }
    /// False when the centroid range is too small to divide by (denormal or 0) or not finite.
    [[nodiscard]] bool usable() const {
        return std::isfinite(lo) && scale > 0 && scale <= std::numeric_limits<float>::max();
    }

    void add(Ref& r) {
        const Row l = r.lo_row(), h = r.hi_row();  // before the store to `bin`, in h's pad lane
        const std::ptrdiff_t k = bin_index(r, axis, lo, scale, last);
        r.bin = std::uint32_t(k) + key_bias;
        box[k].grow(l, h);
        centres[k].grow(l + h);
        ++n[k];
    }
    void add(Ref* refs, std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) add(refs[i]);
    }
    void merge(const Binning& b) {
        for (int k = 0; k < count; ++k) {
            box[k].grow(b.box[k]);
            centres[k].grow(b.centres[k]);
            n[k] += b.n[k];
        }
    }
};

/// Sets the centroid bounds of `b` to twice its box, which contains its doubled centroids: enough
/// for the sides of a small node (their axis and the sweep's check for coincident centroids), not
/// for bins (a large primitive would stretch them over empty space and raise the SAH cost:
/// docs/benchmarks.md, "Build: centroid bounds").
void approximate_centres(Bounds& b) {
    for (int a = 0; a < 3; ++a) {
        b.centres.lo[a] = 2 * b.box.lo[a];
        b.centres.hi[a] = 2 * b.box.hi[a];
    }
}

/// Whether a node is split by binning: more than a few primitives whose centroids differ.
bool binned_node(std::int32_t count, const Bounds& b) {
    const int axis = longest_axis(b.centres);
    return count > small_node && b.centres.hi[axis] - b.centres.lo[axis] > 0;
}

/// A chosen split: primitives [begin, mid) left, [mid, end) right, with both sides' bounds;
/// `cost` is the SAH cost relative to the node (1 + expected primitive tests), or inf if none.
struct Split {
    std::int32_t mid = 0;
    float cost = inf;
    Bounds left, right;
};

/// Where the partition bins one side's primitives for that side's split: `Binning::add` with
/// the parameters in locals (the loop's stores could alias them in memory), alternating between
/// two sets of bins: `at` is the address of the set the next primitive goes to, and `at ^ flip`
/// the other's (flip 0: one set).
struct Sink {
    std::uintptr_t at = 0, flip = 0;
    int axis = 0;
    float lo = 0, scale = 0, last = 0;

    void add(Ref& r) {
        const Row l = r.lo_row(), h = r.hi_row();  // before the store to `bin`, in h's pad lane
        const std::ptrdiff_t k = bin_index(r, axis, lo, scale, last);
        r.bin = std::uint32_t(k) + key_bias;
        Binning& b = *reinterpret_cast<Binning*>(at);
        at ^= flip;
        b.box[k].grow(l, h);
        b.centres[k].grow(l + h);
        ++b.n[k];
    }
};

/// Hoare partition of refs[begin, end) by bin (`Ref::bin` < `best` left): [begin, i) is left, [j, end) right;
/// the strays of both ends swap. Each primitive is binned for its side's split as it is placed,
/// when that side is binned (`BinLeft`, `BinRight`). Returns the first right position.
template <bool BinLeft, bool BinRight>
std::int32_t partition(Ref* refs, std::int32_t begin, std::int32_t end, std::uint32_t best, Sink left, Sink right) {
    std::int32_t i = begin, j = end;
    for (;;) {
        for (; i < j && refs[i].bin < best; ++i)
            if constexpr (BinLeft) left.add(refs[i]);
        for (; i < j && refs[j - 1].bin >= best; --j)
            if constexpr (BinRight) right.add(refs[j - 1]);
        if (i == j) return i;
        std::swap(refs[i], refs[j - 1]);
        if constexpr (BinLeft) left.add(refs[i]);
        if constexpr (BinRight) right.add(refs[j - 1]);
        ++i;
        --j;
    }
}

/// `partition`, binning the sides that are `on`. Not inlined: its loops get the registers to
/// themselves (inlined in `Builder::binned` they spilled the sinks' addresses, ~20 M instructions
/// on terrain1M, as soon as `binned` had another branch).
[[gnu::noinline]] std::int32_t partition_binning(Ref* refs, std::int32_t begin, std::int32_t end, std::uint32_t best,
                                                 Sink left, Sink right, bool left_on, bool right_on) {
    return left_on ? (right_on ? partition<true, true>(refs, begin, end, best, left, right)
                               : partition<true, false>(refs, begin, end, best, left, right))
                   : (right_on ? partition<false, true>(refs, begin, end, best, left, right)
                               : partition<false, false>(refs, begin, end, best, left, right));
}

/// Bins in use while a node at one depth is split: its children's (two sets each), and its
/// own when its parent could not fill them. Kept per depth, out of the recursion's frames.
struct LevelBins {
    Binning child[2][2];  // [side][set]: the second set takes odd positions on large sides
    Binning own;
};

/// Bins refs[from, to) into `set` (one or two sets, `two`) as the serial partition's Sink does: the
/// left side in increasing positions, its k-th primitive (from `first`, the side's first position)
/// into set k % 2; the right side (`down`) in decreasing positions, the k-th from `first` (the
/// side's last position + 1) into set k % 2. So a chunk's bins hold what the serial pass put
/// there from the same positions, grown in the same order.
void bin_run(Ref* refs, std::int32_t from, std::int32_t to, bool down, std::int32_t first, Binning (&set)[2],
             bool two) {
    if (from >= to) return;
    const std::int32_t start = down ? first - to : from - first;  // rank of the run's first primitive
    const auto a0 = reinterpret_cast<std::uintptr_t>(&set[0]), a1 = reinterpret_cast<std::uintptr_t>(&set[1]);
    Sink s{two && (start & 1) ? a1 : a0, two ? a0 ^ a1 : 0, set[0].axis, set[0].lo, set[0].scale, set[0].last};
    if (down)
        for (std::int32_t p = to; p-- > from;) s.add(refs[p]);
    else
        for (std::int32_t p = from; p < to; ++p) s.add(refs[p]);
}

struct Builder {
    Ref* refs;
    std::deque<LevelBins> levels = {};  ///< levels[d]: for the node being split at depth d

    /// `node` as a leaf of refs[begin, end), box `b.box`: what every node starts as.
    static void set_leaf(BvhNode& node, std::int32_t begin, std::int32_t end, const Bounds& b) {
        // memcpy: the node never overlaps `b`, so no run-time check of the two for aliasing.
        std::memcpy(node.lo, b.box.lo, sizeof node.lo);
        std::memcpy(node.hi, b.box.hi, sizeof node.hi);
        node.first = begin;
        node.count = std::int16_t(end - begin);
    }

    /// The first half of `build`, for a node of more than 2 primitives (refs[begin, end), bounds
    /// `b`, at `depth`): -1 if it stays a leaf; else chooses its split (`split`, and the
    /// children's bins in `child_bins`, null where the partition did not fill them) and returns
    /// its axis. `threads` > 1: a large node's partition on two threads.
    [[gnu::always_inline]] int open(std::int32_t begin, std::int32_t end, const Bounds& b, const Binning* bins,
                                    std::size_t depth, int threads, Split& split, const Binning* (&child_bins)[2]) {
        const std::int32_t count = end - begin;
        const int axis = longest_axis(b.centres);
        if (!(b.centres.hi[axis] - b.centres.lo[axis] > 0)) {
            if (count <= max_leaf) return -1;
            split = halve(begin, end);
        } else if (count <= small_node) {
            split = sweep(begin, end, b, axis);
            // A leaf when splitting costs more than testing everything (one traversal step
            // costs about one primitive test).
            if (count <= max_leaf && split.cost >= float(count)) return -1;
        } else {
            if (levels.size() <= depth) levels.resize(depth + 1);
            LevelBins& level = levels[depth];
            if (bins == nullptr) {
                level.own.reset(b, bins_for(count));
                if (level.own.usable()) level.own.add(refs, std::size_t(begin), std::size_t(end));
                bins = &level.own;
            }
            const bool on_two = threads > 1 && count > parallel_node;  // where the subtrees fork
            split = bins->usable() ? binned(begin, end, b, *bins, level, child_bins, on_two) : median(begin, end, axis);
        }
        return axis;
    }

    /// Builds the subtree of refs[begin, end) (bounds `b`, at `depth`, the root 0) into `nodes`,
    /// its root at nodes[slot]; returns its depth (a leaf: 1). `bins`: the node's bins if the
    /// parent filled them (else null). `threads` > 1 builds the subtrees of large nodes at once.
    /// Nodes are laid out depth first, a node's two children side by side: the same array
    /// whatever `threads` is.
    int build(BvhNodes& nodes, std::size_t slot, std::int32_t begin, std::int32_t end, const Bounds& b,
              const Binning* bins, std::size_t depth, int threads) {
        BvhNode& node = nodes[slot];
        set_leaf(node, begin, end, b);
        if (end - begin <= 2) return 1;
        Split split;
        const Binning* child_bins[2] = {};
        const int axis = open(begin, end, b, bins, depth, threads, split, child_bins);
        if (axis < 0) return 1;
        node.count = 0;
        node.axis = std::int16_t(axis);
        const std::size_t first = nodes.size();
        node.first = std::int32_t(first);
        nodes.resize(first + 2);
        if (threads > 1 && end - begin > parallel_node)
            return build_forked(nodes, first, begin, end, split, child_bins, depth, threads);
        const int depth_left = build(nodes, first, begin, split.mid, split.left, child_bins[0], depth + 1, 1);
        const int depth_right = build(nodes, first + 1, split.mid, end, split.right, child_bins[1], depth + 1, 1);
        return 1 + std::max(depth_left, depth_right);
    }

    /// `build`'s two subtrees of nodes[first] (children of a node at `depth`, split by `split`,
    /// `child_bins`) on two threads, in the array `build` gives on one. Each thread first opens one
    /// side (the two sides' partitions at once); the sides' children (up to four subtrees) are then
    /// shared out, largest first, to the thread with fewer primitives so far (the two sides are
    /// often unequal, their halves even out). Each subtree is built by a Builder of its own: the
    /// first (in the array's order) in place, the others into arrays of their own, appended in
    /// order after the join. Not inlined, so that the serial recursion keeps its frame and its
    /// inlined sweeps (inlined, a fork block made GCC call `sweep` out of line: +42 M
    /// instructions on terrain1M).
    [[gnu::noinline]] int build_forked(BvhNodes& nodes, std::size_t first, std::int32_t begin,
                                       std::int32_t end, const Split& split, const Binning* const (&child_bins)[2],
                                       std::size_t depth, int threads) {
        struct Side {
            std::int32_t begin, end;
            const Bounds* bounds;
            const Binning* bins;
            Builder builder;  // its levels hold the bins its partition fills for its children
            BvhNode node = {};
            int axis = -1;    // >= 0: split (`s`, `child_bins`); else a leaf
            Split s = {};
            const Binning* child_bins[2] = {};
        };
        Side side[2] = {{begin, split.mid, &split.left, child_bins[0], Builder{refs}},
                        {split.mid, end, &split.right, child_bins[1], Builder{refs}}};
        const auto open_side = [&](Side& x) {
            set_leaf(x.node, x.begin, x.end, *x.bounds);
            if (x.end - x.begin > 2)
                x.axis = x.builder.open(x.begin, x.end, *x.bounds, x.bins, depth + 1, 1, x.s, x.child_bins);
        };
        fork_join(true, [&] { open_side(side[1]); }, [&] { open_side(side[0]); });

        struct Task {
            int side, child;
            std::int32_t begin, end;
            const Bounds* bounds;
            const Binning* bins;
            BvhNodes nodes = {};  // its subtree, its root first (unused by the first task)
            int depth = 0;
        };
        std::vector<Task> tasks;  // in the array's order
        tasks.reserve(4);
        for (int k = 0; k < 2; ++k)
            if (side[k].axis >= 0) {
                const Split& x = side[k].s;
                tasks.push_back(Task{k, 0, side[k].begin, x.mid, &x.left, side[k].child_bins[0]});
                tasks.push_back(Task{k, 1, x.mid, side[k].end, &x.right, side[k].child_bins[1]});
            }
        // The first task's side's children go next in the array, then its subtree, in place.
        const std::size_t first_pair = nodes.size();
        if (!tasks.empty()) nodes.resize(first_pair + 2);
        // Largest first to the thread with fewer primitives so far (ties: thread 0). Which thread
        // builds which task changes nothing in the array.
        std::vector<int> order(tasks.size()), on(tasks.size());
        for (std::size_t t = 0; t < tasks.size(); ++t) order[t] = int(t);
        const auto size = [&](int t) { return tasks[std::size_t(t)].end - tasks[std::size_t(t)].begin; };
        std::stable_sort(order.begin(), order.end(), [&](int p, int q) { return size(p) > size(q); });
        std::int64_t load[2] = {0, 0};
        for (const int t : order) {
            const int to = load[1] < load[0] ? 1 : 0;
            on[std::size_t(t)] = to;
            load[to] += size(t);
        }
        const auto run = [&](int thread) {
            const int sub_threads = thread == 0 ? threads / 2 : threads - threads / 2;
            for (std::size_t t = 0; t < tasks.size(); ++t) {
                if (on[t] != thread) continue;
                Task& task = tasks[t];
                Builder sub{refs};
                if (t == 0) {
                    task.depth = sub.build(nodes, first_pair + std::size_t(task.child), task.begin, task.end,
                                           *task.bounds, task.bins, depth + 2, sub_threads);
                    continue;
                }
                task.nodes.reserve(2 * std::size_t(task.end - task.begin));
                task.nodes.resize(1);
                task.depth = sub.build(task.nodes, 0, task.begin, task.end, *task.bounds, task.bins, depth + 2,
                                       sub_threads);
            }
        };
        fork_join(true, [&] { run(1); }, [&] { run(0); });

        // Where each later task's nodes after its root go (`base`: its nodes[1]), and each split
        // side's pair of children; then the tasks renumbered, each thread its own, and appended.
        std::vector<std::size_t> base(tasks.size(), 0);
        std::size_t pair_at[2] = {0, 0};
        {
            std::size_t at = nodes.size();  // after the first side's pair and the first task's subtree
            for (std::size_t t = 0; t < tasks.size(); ++t) {
                if (t == 0) {
                    pair_at[tasks[t].side] = first_pair;
                    continue;
                }
                if (tasks[t].child == 0) {  // the second side: its pair first
                    pair_at[tasks[t].side] = at;
                    at += 2;
                }
                base[t] = at;
                at += tasks[t].nodes.size() - 1;
            }
        }
        const auto renumber = [&](int thread) {
            for (std::size_t t = 1; t < tasks.size(); ++t) {
                if (on[t] != thread) continue;
                const auto shift = std::int32_t(base[t] - 1);  // nodes[k] goes to base + k - 1 for k >= 1
                for (BvhNode& n : tasks[t].nodes)
                    if (n.count == 0) n.first += shift;
            }
        };
        fork_join(true, [&] { renumber(1); }, [&] { renumber(0); });
        for (std::size_t t = 1; t < tasks.size(); ++t) {
            if (tasks[t].child == 0) nodes.resize(nodes.size() + 2);  // the second side's pair
            nodes[pair_at[tasks[t].side] + std::size_t(tasks[t].child)] = tasks[t].nodes[0];
            nodes.insert(nodes.end(), tasks[t].nodes.begin() + 1, tasks[t].nodes.end());
            BvhNodes().swap(tasks[t].nodes);
        }
        int side_depth[2] = {1, 1};
        for (int k = 0; k < 2; ++k) {
            if (side[k].axis >= 0) {
                side[k].node.count = 0;
                side[k].node.axis = std::int16_t(side[k].axis);
                side[k].node.first = std::int32_t(pair_at[k]);
            }
            nodes[first + std::size_t(k)] = side[k].node;
        }
        for (const Task& task : tasks) side_depth[task.side] = std::max(side_depth[task.side], 1 + task.depth);
        return 1 + std::max(side_depth[0], side_depth[1]);
    }

    /// Binned SAH (Wald 2007): sweep the planes between `bins`, partition in place. The sides'
    /// bounds are the unions of their bins, so the partition can bin each side for its own split
    /// (into `level`, pointed to by `child_bins`) as it goes: one pass over the primitives per level.
    Split binned(std::int32_t begin, std::int32_t end, const Bounds& b, const Binning& bins, LevelBins& level,
                 const Binning* (&child_bins)[2], bool parallel) {
        const float s = area_scale(b.box);
        // Plane k (1 <= k < count) has bins [0, k) on its left, [k, count) on its right: the
        // sides' boxes (prefix unions, grown in the order of a sweep) at k - 1 of two row sets,
        // their half areas four at a time.
        BoxRows<max_bins> left_rows, right_rows;
        alignas(16) float left_area[max_bins], right_area[max_bins];
        std::int32_t right_n[max_bins];
        const int planes = bins.count - 1;
        {
            Box acc;
            std::int32_t n = 0;
            for (int k = bins.count - 1; k > 0; --k) {
                acc.grow(bins.box[k]);
                n += bins.n[k];
                right_rows.set(k - 1, acc);
                right_n[k] = n;
            }
            Box left;
            for (int k = 1; k < bins.count; ++k) {
                left.grow(bins.box[k - 1]);
                left_rows.set(k - 1, left);
            }
        }
        left_rows.pad(planes);
        right_rows.pad(planes);
        half_areas(left_rows, planes, s, left_area);
        half_areas(right_rows, planes, s, right_area);
        Split split;
        std::int32_t nl = 0;
        int best = -1;
        for (int k = 1; k < bins.count; ++k) {
            nl += bins.n[k - 1];
            if (nl == 0 || right_n[k] == 0) continue;
            const float cost = left_area[k - 1] * float(nl) + right_area[k - 1] * float(right_n[k]);
            if (cost < split.cost) {
                split.cost = cost;
                best = k;
            }
        }
        if (best < 0) return median(begin, end, bins.axis);
        split.cost = 1.f + split.cost / std::max(b.box.half_area(s), 1e-30f);
        const std::int32_t n_side[2] = {end - begin - right_n[best], right_n[best]};
        Bounds* side[2] = {&split.left, &split.right};
        for (int k = 0; k < bins.count; ++k) {
            side[k < best ? 0 : 1]->box.grow(bins.box[k]);
            side[k < best ? 0 : 1]->centres.grow(bins.centres[k]);
        }
        // Neighbours often share a bin; on large sides a second set of bins makes two independent
        // chains of min/max through memory instead of one.
        Sink to[2];
        bool on[2] = {false, false}, two[2] = {false, false};
        for (int k = 0; k < 2; ++k) {
            if (!binned_node(n_side[k], *side[k])) continue;
            Binning* set = level.child[k];
            set[0].reset(*side[k], bins_for(n_side[k]));
            child_bins[k] = &set[0];
            if (!set[0].usable()) continue;
            on[k] = true;
            two[k] = n_side[k] > 512;
            const auto at = reinterpret_cast<std::uintptr_t>(&set[0]);
            to[k] = Sink{at, two[k] ? at ^ reinterpret_cast<std::uintptr_t>(&set[1]) : 0, set[0].axis, set[0].lo,
                         set[0].scale, set[0].last};
            if (two[k]) set[1].reset(*side[k], set[0].count);
        }
        const std::uint32_t plane = std::uint32_t(best) + key_bias;
        if (parallel && (on[0] || on[1])) {
            const unsigned flags = unsigned(on[0]) | unsigned(on[1]) << 1 | unsigned(two[0]) << 2 | unsigned(two[1]) << 3;
            split.mid = partition_on_two(begin, end, plane, split.left, split.right, flags, level);
        } else {
            split.mid = partition_binning(refs, begin, end, plane, to[0], to[1], on[0], on[1]);
        }
        for (int k = 0; k < 2; ++k)
            if (two[k]) level.child[k][0].merge(level.child[k][1]);
        return split;
    }

    /// `partition` of a large node on two threads, binning the sides into `level.child` as the
    /// serial pass does (`flags`: bits 0 and 1 `binned`'s `on`, bits 2 and 3 its `two`): the
    /// serial partition's swaps alone (the same permutation), then both threads bin half of the
    /// range each, into bins of their own merged in the serial pass's order, so the same bins bit
    /// for bit (the min/max of equal floats keeps the one grown first: the order matters for
    /// signed zeros).
    [[gnu::noinline]] std::int32_t partition_on_two(std::int32_t begin, std::int32_t end, std::uint32_t plane,
                                                    const Bounds& left, const Bounds& right, unsigned flags,
                                                    LevelBins& level) {
        const bool on[2] = {(flags & 1) != 0, (flags & 2) != 0}, two[2] = {(flags & 4) != 0, (flags & 8) != 0};
        const std::int32_t mid = partition<false, false>(refs, begin, end, plane, Sink{}, Sink{});
        const std::int32_t half = begin + (end - begin) / 2;
        const Bounds* side[2] = {&left, &right};
        const int sets[2] = {on[0] ? (two[0] ? 2 : 1) : 0, on[1] ? (two[1] ? 2 : 1) : 0};
        struct Sets {
            Binning bins[2][2];
        };
        const auto other_sets = std::make_unique<Sets>();  // the other thread's `level.child`
        Binning(&other)[2][2] = other_sets->bins;
        for (int k = 0; k < 2; ++k)
            for (int t = 0; t < sets[k]; ++t) other[k][t].reset(*side[k], level.child[k][0].count);
        const auto bin_chunk = [&](std::int32_t lo, std::int32_t hi, Binning (&into)[2][2]) {
            if (on[0]) bin_run(refs, lo, std::min(hi, mid), false, begin, into[0], two[0]);
            if (on[1]) bin_run(refs, std::max(lo, mid), hi, true, end, into[1], two[1]);
        };
        fork_join(
            true, [&] { bin_chunk(half, end, other); }, [&] { bin_chunk(begin, half, level.child); });
        // Left side: this thread's chunk came first in the serial order; right side: the other's.
        for (int t = 0; t < sets[0]; ++t) level.child[0][t].merge(other[0][t]);
        for (int t = 0; t < sets[1]; ++t) {
            other[1][t].merge(level.child[1][t]);
            level.child[1][t] = other[1][t];
        }
        return mid;
    }

    /// Exact SAH over the sorted centroids of a small node: every plane between neighbours. The
    /// sides' boxes come from the sweeps.
    [[gnu::always_inline]] Split sweep(std::int32_t begin, std::int32_t end, const Bounds& b, int axis) {
        const std::int32_t n = end - begin;
        Ref* r = refs + begin;
        // Insertion sort in place: linear when a parent already sorted them on this axis.
        for (std::int32_t k = 1; k < n; ++k) {
            const Ref key = r[k];
            const float c = key.centre(axis);
            std::int32_t m = k;
            for (; m > 0 && c < r[m - 1].centre(axis); --m) r[m] = r[m - 1];
            r[m] = key;
        }
        Split split;
        if (r[0].centre(axis) == r[n - 1].centre(axis)) return n <= max_leaf ? split : halve(begin, end);
        const float s = area_scale(b.box);
        // The plane before r[k] (1 <= k < n): the sides' boxes, prefix unions grown in the order
        // of a sweep, at k - 1 of two row sets; their half areas four at a time.
        BoxRows<small_node> left_rows, right_rows;
        alignas(16) float left_area[small_node], right_area[small_node];
        {
            Row acc_lo(inf), acc_hi(-inf);
            for (std::int32_t k = n - 1; k > 0; --k) {
                acc_lo = grown_lo(acc_lo, r[k].lo_row());
                acc_hi = grown_hi(acc_hi, r[k].hi_row());
                right_rows.set(int(k - 1), acc_lo, acc_hi);
            }
            Row left_lo(inf), left_hi(-inf);
            for (std::int32_t k = 1; k < n; ++k) {
                left_lo = grown_lo(left_lo, r[k - 1].lo_row());
                left_hi = grown_hi(left_hi, r[k - 1].hi_row());
                left_rows.set(int(k - 1), left_lo, left_hi);
            }
        }
        left_rows.pad(int(n - 1));
        right_rows.pad(int(n - 1));
        half_areas(left_rows, int(n - 1), s, left_area);
        half_areas(right_rows, int(n - 1), s, right_area);
        std::int32_t best = 1;
        bool found = false;
        for (std::int32_t k = 1; k < n; ++k) {
            const float cost = left_area[k - 1] * float(k) + right_area[k - 1] * float(n - k);
            if (cost < split.cost) {
                split.cost = cost;
                best = k;
                found = true;
            }
        }
        split.cost = 1.f + split.cost / std::max(b.box.half_area(s), 1e-30f);
        split.mid = begin + best;
        // No cost below inf (areas that overflow): the left box stays empty, as it always has.
        if (found) split.left.box = left_rows.box(int(best - 1));
        split.right.box = right_rows.box(int(best - 1));
        approximate_centres(split.left);
        approximate_centres(split.right);
        return split;
    }

    /// The median split along `axis` (ties by id): when no bin plane separates anything.
    Split median(std::int32_t begin, std::int32_t end, int axis) {
        std::nth_element(refs + begin, refs + begin + (end - begin) / 2, refs + end, [axis](const Ref& p, const Ref& q) {
            const float cp = p.centre(axis), cq = q.centre(axis);
            return cp < cq || (cp == cq && p.key < q.key);
        });
        return halve(begin, end);
    }

    /// refs[begin, end) cut in the middle of its order, for a node whose centroids all coincide
    /// on its longest axis (no plane separates them) and, after sorting, for `median`.
    Split halve(std::int32_t begin, std::int32_t end) const {
        Split split;
        split.mid = begin + (end - begin) / 2;
        split.left = bounds_of(refs, begin, split.mid);
        split.right = bounds_of(refs, split.mid, end);
        return split;
    }

};

/// Fills refs[0, n) with the padded boxes of all primitives; returns their bounds. The boxes come
/// from `boxes` a block at a time, so they are padded while still in cache.
/// SIMD: a `Box3` (lo x, y, z, then hi x, y, z: 24 bytes) is read as two overlapping rows, its
/// bytes [0, 16) (lo and hi.x in the pad lane) and [8, 24) (lo.z, then hi) turned into
/// (hi x, y, z, hi z); the padded rows are stored whole, then the id and the bin over their pad
/// lanes.
Bounds make_refs(const BoxSource& boxes, Ref* refs, std::size_t n, int threads) {
    static_assert(sizeof(Box3) == 24 && offsetof(Box3, hi) == 12);
    std::vector<Bounds> part(std::size_t(threads), Bounds{});
    parallel_chunks(n, threads, [&](int t, std::size_t begin, std::size_t end) {
        constexpr std::size_t block = 256;
        std::vector<Box3> in(block);
        Ref* const out = refs;  // a local: the stores below cannot alias it, so it stays in a register
        Bounds b;
        for (std::size_t i0 = begin; i0 < end; i0 += block) {
            const std::size_t i1 = std::min(end, i0 + block);
            boxes(i0, i1, in.data());
            for (std::size_t i = i0; i < i1; ++i) {
                const auto* bytes = reinterpret_cast<const unsigned char*>(&in[i - i0]);
                Row lo = _mm_loadu_ps(reinterpret_cast<const float*>(bytes));
                const __m128 tail = _mm_loadu_ps(reinterpret_cast<const float*>(bytes + 8));
                Row hi = _mm_shuffle_ps(tail, tail, _MM_SHUFFLE(3, 3, 2, 1));
                // The largest extent, folded x, y, z from 0 as std::max(extent, hi - lo) does.
                alignas(16) float d[4];
                (hi - lo).store_aligned(d);
                const float extent = std::max(std::max(std::max(0.f, d[0]), d[1]), d[2]);
                pad_rows(lo, hi, extent);
                lo.store_aligned(out[i].lo);  // its pad lane is `key`, set next
                hi.store_aligned(out[i].hi);  // its pad lane is `bin`
                out[i].key = std::uint32_t(i) + key_bias;
                out[i].bin = key_bias;
                b.grow(xyz(lo), xyz(hi));
            }
        }
        part[std::size_t(t)] = b;
    });
    for (std::size_t t = 1; t < part.size(); ++t) part[0].grow(part[t]);
    return part[0];
}

/// Leaf count, largest leaf and SAH cost (node areas relative to the root's). Two fixed halves
/// of the nodes, on two threads if `threads` > 1, summed in order: the same figures either way.
void gather_stats(const Bvh& bvh, int threads, BvhStats& s) {
    const auto area = [](const BvhNode& n) { return box_area(n.lo, n.hi); };
    struct Part {
        std::size_t leaves = 0, max_leaf = 0;
        double weighted = 0;  // sum of node area times (leaf: primitives; inner: 1)
    };
    Part part[2];
    const auto sum = [&](int t, std::size_t begin, std::size_t end) {
        Part& p = part[t];
        for (std::size_t k = begin; k < end; ++k) {
            const BvhNode& n = bvh.nodes[k];
            if (n.count > 0) {
                ++p.leaves;
                p.max_leaf = std::max<std::size_t>(p.max_leaf, std::size_t(n.count));
            }
            p.weighted += area(n) * (n.count > 0 ? double(n.count) : 1.0);
        }
    };
    const std::size_t half = bvh.nodes.size() / 2;
    fork_join(threads > 1 && half > std::size_t(parallel_node), [&] { sum(1, half, bvh.nodes.size()); },
              [&] { sum(0, 0, half); });
    s.leaves = part[0].leaves + part[1].leaves;
    s.max_leaf = std::max(part[0].max_leaf, part[1].max_leaf);
    const double root_area = area(bvh.nodes[0]), weighted = part[0].weighted + part[1].weighted;
    s.sah_cost = root_area > 0 ? weighted / root_area : double(bvh.nodes.size() + bvh.prims.size() - s.leaves);
}

}  // namespace

Bvh build_bvh(std::size_t n, const BoxSource& boxes, int threads) {
    const auto t0 = std::chrono::steady_clock::now();
    Bvh bvh;
    if (n > 0) {
        // Setup and the root's binning (a pass over everything each) in parallel too; the bins
        // merge exactly, so the tree does not depend on `threads`.
        const int setup_threads = threads > 1 && n > std::size_t(parallel_node) ? 2 : 1;
        // Not initialised: make_refs writes every record. Frame memory: a build that follows
        // another finds its pages there (bvh/memory.h).
        const FrameArray<Ref> refs(n);
        const Bounds root = make_refs(boxes, refs.get(), n, setup_threads);
        Builder b{refs.get()};
        std::optional<Binning> bins;
        if (binned_node(std::int32_t(n), root)) {
            std::vector<Binning> part(static_cast<std::size_t>(setup_threads));
            for (Binning& p : part) p.reset(root, bins_for(std::int32_t(n)));
            if (part[0].usable()) {
                parallel_chunks(n, setup_threads, [&](int t, std::size_t begin, std::size_t end) {
                    part[std::size_t(t)].add(refs.get(), begin, end);
                });
                for (std::size_t t = 1; t < part.size(); ++t) part[0].merge(part[t]);
                bins = part[0];
            }
        }
        bvh.nodes.reserve(2 * n);  // frame memory: on huge pages (bvh/memory.h)
        bvh.nodes.resize(1);
        bvh.stats.depth =
            std::size_t(b.build(bvh.nodes, 0, 0, std::int32_t(n), root, bins ? &*bins : nullptr, 0, threads));
        bvh.prims.resize(n);
        parallel_chunks(n, setup_threads, [&](int, std::size_t begin, std::size_t end) {
            for (std::size_t i = begin; i < end; ++i) bvh.prims[i] = refs[i].id();
        });
        gather_stats(bvh, threads, bvh.stats);
        bvh.stats.nodes = bvh.nodes.size();
        bvh.stats.mean_leaf = double(n) / double(bvh.stats.leaves);
    }
    bvh.stats.build_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return bvh;
}

std::string describe_bvh(const BvhStats& s) {
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "bvh: %s, %s, depth %zu, leaf size mean %.2f max %zu, SAH cost %.2f, built in %.3f s\n",
                  count_of(s.nodes, "node", "nodes").c_str(), count_of(s.leaves, "leaf", "leaves").c_str(), s.depth, s.mean_leaf, s.max_leaf, s.sah_cost, s.build_seconds);
    return buf;
}

}  // namespace rt
