// --stats: counts, times and lane utilisation of a render as JSON.
#include "app/stats_json.h"

#include <nlohmann/json.hpp>

namespace rt::app {

std::string stats_json(const StatsInput& in, const RenderResult& result, const nlohmann::ordered_json& distributed) {
    using nlohmann::ordered_json;
    std::uint64_t primary = 0, secondary = 0, shadow = 0;
    ordered_json bounces = ordered_json::array();
    for (std::size_t d = 0; d < result.counters.bounces.size(); ++d) {
        const BounceStats& b = result.counters.bounces[d];
        if (b.rays == 0 && b.shadow_rays == 0) continue;
        (d == 0 ? primary : secondary) += b.rays;
        shadow += b.shadow_rays;
        ordered_json j;
        j["depth"] = d;
        j["rays"] = b.rays;
        j["shadow_rays"] = b.shadow_rays;
        j["lane_utilization"] = b.lanes_issued ? double(b.lanes_live) / double(b.lanes_issued) : 0.0;
        if (in.mode == Mode::wavefront) {
            // Had these rays stayed in their parents' packets (as in packet mode): the share of
            // lanes they would have filled. Depth 0 is generated full.
            j["lane_utilization_before_compaction"] =
                d == 0 ? j["lane_utilization"].get<double>()
                       : (b.lanes_uncompacted ? double(b.lanes_live) / double(b.lanes_uncompacted) : 0.0);
            j["time_s"] = {{"intersect", b.seconds_intersect}, {"shade", b.seconds_shade},
                           {"shadow", b.seconds_shadow}, {"compact", b.seconds_compact}};
        }
        bounces.push_back(j);
    }
    const std::uint64_t total = primary + secondary + shadow;
    ordered_json j;
    j["scene"] = in.scene;
    j["mode"] = mode_name(in.mode);
    j["isa"] = simd::isa_name(result.isa);
    j["lanes"] = result.lanes;
    j["threads"] = in.threads;
    j["width"] = in.width;
    j["height"] = in.height;
    j["samples"] = in.samples;
    j["rays"] = {{"primary", primary}, {"shadow", shadow}, {"secondary", secondary}, {"total", total}};
    j["time_s"] = {{"load", in.load_s}, {"build", in.build_s}, {"render", in.render_s}, {"write", in.write_s}};
    j["mrays_per_s"] = in.render_s > 0 ? double(total) / in.render_s / 1e6 : 0.0;
    j["bounces"] = bounces;
    if (!distributed.is_null()) j["distributed"] = distributed;
    return j.dump(2) + "\n";
}

}  // namespace rt::app
