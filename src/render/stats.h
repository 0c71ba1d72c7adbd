// Render counters: rays per bounce, lane utilisation, and time per stage (what --stats prints).
#pragma once

#include <cstdint>
#include <vector>

namespace rt {

/// One bounce (depth) of the ray tree. Lane counts measure the closest-hit intersection work:
/// `lanes_issued` lanes were run, `lanes_live` of them carried a live ray.
struct BounceStats {
    std::uint64_t rays = 0;          ///< rays whose closest hit was searched at this depth
    std::uint64_t shadow_rays = 0;   ///< shadow rays cast from hits at this depth
    std::uint64_t lanes_issued = 0;
    std::uint64_t lanes_live = 0;
    /// wavefront only: the share of lanes the rays of this depth would fill if they were traced
    /// in the packets of their parents (before compaction); 0 elsewhere.
    std::uint64_t lanes_uncompacted = 0;
    double seconds_intersect = 0, seconds_shade = 0, seconds_shadow = 0, seconds_compact = 0;

    void add(const BounceStats& o) {
        rays += o.rays; shadow_rays += o.shadow_rays; lanes_issued += o.lanes_issued; lanes_live += o.lanes_live;
        lanes_uncompacted += o.lanes_uncompacted;
        seconds_intersect += o.seconds_intersect; seconds_shade += o.seconds_shade;
        seconds_shadow += o.seconds_shadow; seconds_compact += o.seconds_compact;
    }
};

/// Counters of one thread, or of a whole render after merging.
struct RenderCounters {
    std::vector<BounceStats> bounces;  ///< index = depth

    BounceStats& at(int depth) {
        if (bounces.size() <= std::size_t(depth)) bounces.resize(std::size_t(depth) + 1);
        return bounces[std::size_t(depth)];
    }
    void add(const RenderCounters& o) {
        for (std::size_t d = 0; d < o.bounces.size(); ++d) at(int(d)).add(o.bounces[d]);
    }
};

}  // namespace rt
