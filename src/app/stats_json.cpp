// --stats: counts, times and lane utilisation of a render as JSON.
#include "app/stats_json.h"

#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "app/machine.h"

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
    if (in.crop) j["crop"] = {in.crop->x0, in.crop->y0, in.crop->x1, in.crop->y1};
    j["rays"] = {{"primary", primary}, {"shadow", shadow}, {"secondary", secondary}, {"total", total}};
    j["time_s"] = {{"load", in.load_s}, {"build", in.build_s}, {"render", in.render_s}, {"write", in.write_s}};
    if (in.elapsed_s > 0) j["time_s"]["elapsed"] = in.elapsed_s;
    j["mrays_per_s"] = in.render_s > 0 ? double(total) / in.render_s / 1e6 : 0.0;
    j["bounces"] = bounces;
    if (!result.thread_times.empty()) {
        ordered_json threads = ordered_json::array();
        for (const ThreadTime& t : result.thread_times)
            threads.push_back({{"tiles", t.tiles}, {"in_tiles_s", t.busy_seconds}, {"cpu_s", t.cpu_seconds}});
        j["per_thread"] = threads;
        j["thread_utilization"] = thread_utilization(result);
    }
    const Machine m = this_machine();
    j["machine"] = {{"cpu", m.cpu},       {"isas", m.isas},       {"compiler", m.compiler},
                    {"build_type", m.build_type}, {"version", m.version}, {"commit", m.commit}};
    if (!distributed.is_null()) j["distributed"] = distributed;
    return j.dump(2) + "\n";
}

double thread_utilization(const RenderResult& result) {
    double busy = 0;
    for (const ThreadTime& t : result.thread_times) busy += t.busy_seconds;
    const double available = result.seconds * double(result.thread_times.size());
    return available > 0 ? std::min(1.0, busy / available) : 0.0;
}

std::string summary_text(const StatsInput& in, const RenderResult& result) {
    std::string out;
    char line[256];
    const auto add = [&](const char* format, auto... args) {
        std::snprintf(line, sizeof line, format, args...);
        out += line;
    };
    add("%-6s %12s %12s %7s", "depth", "rays", "shadow rays", "lanes");
    const bool stages = in.mode == Mode::wavefront;
    if (stages) add(" %10s %10s %10s %10s", "intersect", "shade", "shadow", "compact");
    out += "\n";
    std::uint64_t total = 0, live = 0, issued = 0;
    double stage_s[4] = {0, 0, 0, 0};
    for (std::size_t d = 0; d < result.counters.bounces.size(); ++d) {
        const BounceStats& b = result.counters.bounces[d];
        if (b.rays == 0 && b.shadow_rays == 0) continue;
        total += b.rays + b.shadow_rays;
        live += b.lanes_live;
        issued += b.lanes_issued;
        add("%-6zu %12llu %12llu %6.1f%%", d, (unsigned long long)b.rays, (unsigned long long)b.shadow_rays,
            b.lanes_issued ? 100.0 * double(b.lanes_live) / double(b.lanes_issued) : 0.0);
        if (stages) {
            add(" %9.3fs %9.3fs %9.3fs %9.3fs", b.seconds_intersect, b.seconds_shade, b.seconds_shadow,
                b.seconds_compact);
            const double s[4] = {b.seconds_intersect, b.seconds_shade, b.seconds_shadow, b.seconds_compact};
            for (int k = 0; k < 4; ++k) stage_s[k] += s[k];
        }
        out += "\n";
    }
    add("%-6s %25llu %6.1f%%", "all", (unsigned long long)total, issued ? 100.0 * double(live) / double(issued) : 0.0);
    if (stages) add(" %9.3fs %9.3fs %9.3fs %9.3fs", stage_s[0], stage_s[1], stage_s[2], stage_s[3]);
    out += "\n";
    add("time: load %.3f s, build %.3f s, render %.3f s, write %.3f s\n", in.load_s, in.build_s, in.render_s,
        in.write_s);
    if (!result.thread_times.empty()) {
        add("threads: %.1f%% busy (", 100.0 * thread_utilization(result));
        for (std::size_t t = 0; t < result.thread_times.size(); ++t)
            add("%s%d tiles %.3f s", t ? ", " : "", result.thread_times[t].tiles, result.thread_times[t].busy_seconds);
        out += ")\n";
    }
    add("%.2f Mrays/s (%s, %s, %d lanes, %d threads)\n", in.render_s > 0 ? double(total) / in.render_s / 1e6 : 0.0,
        mode_name(in.mode), simd::isa_name(result.isa), result.lanes, in.threads);
    return out;
}

}  // namespace rt::app
