// `raylanes explain`: the ray tree of one pixel, as text or JSON (docs/vectorization.md, 6).
#pragma once

#include <string>
#include <vector>

namespace rt::app {

/// Runs `raylanes explain ARGS` (the arguments after "explain"); returns the exit code.
/// Throws rt::Error (exit code 2) for bad usage, as the other commands do.
int cmd_explain(const std::vector<std::string>& args);

}  // namespace rt::app
