// The machine block of --stats and --report.
#include "app/machine.h"

#include <fstream>

#include "simd/isa.h"

#ifndef RT_VERSION
#define RT_VERSION "unknown"
#endif
#ifndef RT_GIT_COMMIT
#define RT_GIT_COMMIT "unknown"
#endif
#ifndef RT_BUILD_TYPE
#define RT_BUILD_TYPE "unknown"
#endif

namespace rt::app {

namespace {

/// The first "model name" line of /proc/cpuinfo. A kernel file, not user input: procfs reports
/// its size as 0, so it is read as a stream, line by line, and only the first 4096 lines.
std::string cpu_model() {
    std::ifstream in("/proc/cpuinfo");
    std::string line;
    for (int n = 0; n < 4096 && std::getline(in, line); ++n) {
        if (line.rfind("model name", 0) != 0) continue;
        const std::size_t colon = line.find(':');
        if (colon == std::string::npos) break;
        std::string model = line.substr(colon + 1);
        model.erase(0, model.find_first_not_of(" \t"));
        if (model.size() > 200) model.resize(200);
        if (!model.empty()) return model;
    }
    return "unknown";
}

}  // namespace

Machine this_machine() {
    Machine m;
    m.cpu = cpu_model();
    for (simd::Isa isa : simd::built_isas())
        if (simd::cpu_supports(isa)) m.isas.push_back(simd::isa_name(isa));
#if defined(__clang__)
    m.compiler = std::string("clang++ ") + __clang_version__;
#elif defined(__GNUC__)
    m.compiler = std::string("g++ ") + __VERSION__;
#else
    m.compiler = __VERSION__;
#endif
    m.build_type = RT_BUILD_TYPE;
    m.version = RT_VERSION;
    m.commit = RT_GIT_COMMIT;
    return m;
}

}  // namespace rt::app
