// The raylanes command line (README.md, "The CLI"): render, info, diff, and the bare default render.
#pragma once

#include <string>
#include <vector>

namespace rt::app {

/// Runs the CLI on `args` (without argv[0]); returns the exit code (0 done, 1 failure while
/// rendering or writing, 2 bad usage or bad scene). Errors are printed as one line on stderr.
int run(const std::vector<std::string>& args);

}  // namespace rt::app
