// The --stats JSON document (docs/stats.md).
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "render/renderer.h"

namespace rt::app {

struct StatsInput {
    std::string scene;
    Mode mode;
    int threads;
    int width, height, samples;
    double load_s, build_s, render_s, write_s;
    std::optional<PixelWindow> crop = std::nullopt;  ///< --crop: the window written, as "crop"
    /// Wall seconds from the start of the command to the stats (time_s.elapsed); 0: not reported.
    double elapsed_s = 0;
};

/// The stats document for a finished render, pretty-printed, newline-terminated (docs/stats.md):
/// the counts, then the "machine" block (app/machine.h), then `distributed` unless it is null
/// (the "distributed" block of an MPI run, docs/distributed.md).
[[nodiscard]] std::string stats_json(const StatsInput& in, const RenderResult& result,
                                     const nlohmann::ordered_json& distributed = nullptr);

/// The share of the render's thread time spent inside tiles: the sum of per-thread busy seconds
/// over threads x render seconds (1.0: no thread ever waited), 0 without thread times.
[[nodiscard]] double thread_utilization(const RenderResult& result);

/// `render --summary`: rays per bounce, lane utilisation, time per stage and Mrays/s as a short
/// table, newline-terminated (the same figures as stats_json).
[[nodiscard]] std::string summary_text(const StatsInput& in, const RenderResult& result);

}  // namespace rt::app
