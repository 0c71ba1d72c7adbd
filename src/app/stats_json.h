// The --stats JSON document (docs/stats.md).
#pragma once

#include <string>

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
[[nodiscard]] std::string stats_json(const StatsInput& in, const RenderResult& result);

}  // namespace rt::app
