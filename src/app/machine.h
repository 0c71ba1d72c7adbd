// The machine a run happened on: CPU model, ISAs, compiler, build type, raylanes version and commit.
#pragma once

#include <string>
#include <vector>

namespace rt::app {

struct Machine {
    std::string cpu;                ///< "model name" of /proc/cpuinfo; "unknown" where there is none
    std::vector<std::string> isas;  ///< ISAs built into this binary that this CPU runs, narrowest first
    std::string compiler;           ///< e.g. "g++ 12.2.0" (the compiler's __VERSION__)
    std::string build_type;         ///< CMAKE_BUILD_TYPE at configure time
    std::string version;            ///< raylanes' project version
    std::string commit;             ///< `git rev-parse --short HEAD` at configure time; "unknown" without git
};

/// This process's machine (reads /proc/cpuinfo once per call).
[[nodiscard]] Machine this_machine();

}  // namespace rt::app
