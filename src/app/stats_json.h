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
};

/// The stats document for a finished render, pretty-printed, newline-terminated (docs/stats.md):
/// the counts, then the "machine" block (app/machine.h), then `distributed` unless it is null
/// (the "distributed" block of an MPI run, docs/distributed.md).
[[nodiscard]] std::string stats_json(const StatsInput& in, const RenderResult& result,
                                     const nlohmann::ordered_json& distributed = nullptr);

/// `render --summary`: rays per bounce, lane utilisation, time per stage and Mrays/s as a short
/// table, newline-terminated (the same figures as stats_json).
[[nodiscard]] std::string summary_text(const StatsInput& in, const RenderResult& result);

}  // namespace rt::app
