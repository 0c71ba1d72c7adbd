// The --stats JSON document (docs/stats.md).
#pragma once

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
};

/// The stats document for a finished render, pretty-printed, newline-terminated.
/// `distributed`, unless null, is added as the "distributed" block (docs/distributed.md).
[[nodiscard]] std::string stats_json(const StatsInput& in, const RenderResult& result,
                                     const nlohmann::ordered_json& distributed = nullptr);

}  // namespace rt::app
