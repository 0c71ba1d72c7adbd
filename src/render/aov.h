// Arbitrary output values (AOVs): per-pixel pictures of the work behind the image (docs/vectorization.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "image/atomic_file.h"
#include "image/pfm.h"
#include "render/renderer.h"

namespace rt {

/// What an AOV shows per pixel; the sums run over all the pixel's samples.
enum class AovKind {
    lanes,  ///< mean share of live lanes in the packets whose closest-hit query carried the pixel's rays
    nodes,  ///< BVH nodes visited by the pixel's rays, closest and any hit, counted as one ray at a time
    tests,  ///< primitive intersection tests of the pixel's rays, counted as one ray at a time
    depth,  ///< deepest bounce reached (0: only the primary ray was traced)
    rays,   ///< rays traced: primary, reflect/refract and shadow rays
};

/// "lanes", "nodes", "tests", "depth", "rays" (the --aov spellings).
[[nodiscard]] const char* aov_name(AovKind kind);
/// The legend's caption: the name and the unit, e.g. "nodes - bvh nodes per pixel".
[[nodiscard]] std::string aov_caption(AovKind kind);
/// Parses "nodes,lanes" (names in any order, each at most once); throws rt::Error(2) naming the
/// valid names on anything else.
[[nodiscard]] std::vector<AovKind> parse_aov_list(const std::string& text);

/// Per-pixel counters of one tile, indexed by the tile's pixel index (as FilmTile::sum / 3).
struct AovTile {
    std::vector<double> lane_share;          ///< sum over closest-hit queries of live lanes / lanes
    std::vector<std::uint64_t> lane_rays;    ///< closest-hit queries (rays) that lane_share sums over
    std::vector<std::uint64_t> nodes, tests, rays;
    std::vector<std::int32_t> depth;         ///< deepest bounce, -1 before any ray

    void reset(std::size_t pixels);
};

struct AovImage {
    AovKind kind;
    GreyImage values;
};

/// Renders the AOVs `kinds` of `scene` with `options` (mode, ISA, threads as for the image).
/// `lanes` comes from the mode's own packets (a second run of the mode with lane counters);
/// nodes, tests, depth and rays from a deterministic pass that traces every pixel's rays at
/// width 1 with counters, so they are the same for every mode, ISA and thread count.
[[nodiscard]] std::vector<AovImage> render_aovs(const Scene& scene, const RenderOptions& options,
                                                const std::vector<AovKind>& kinds);

/// The AOV file beside `image_path`: "out.png" -> "out.aov-nodes.png" (`ext` ".png" or ".pfm").
[[nodiscard]] std::string aov_path(const std::string& image_path, AovKind kind, const std::string& ext);

/// Stages each AOV beside `image_path` in `outputs` as a false-colour PNG with a legend and as a
/// PFM of its raw values; they reach the disk with the run's other outputs, all or nothing
/// (image/atomic_file.h). Throws rt::Error(1) on failure.
void stage_aov_files(const std::string& image_path, const std::vector<AovImage>& aovs, OutputSet& outputs);

}  // namespace rt
