// Distributed rendering in a build without MPI: one process renders the frame; under mpirun, an error.
#include <cstdlib>

#include "app/distributed.h"
#include "core/error.h"

namespace rt::app {

MpiSession::MpiSession() = default;
MpiSession::~MpiSession() = default;

int rank() {
    // Without MPI the launcher's environment is the only way to know who prints the error.
    for (const char* name : {"OMPI_COMM_WORLD_RANK", "PMI_RANK"}) {
        const char* v = std::getenv(name);
        if (v != nullptr && launched_as_ranks()) return std::atoi(v);
    }
    return 0;
}

Frame render_frame(const Scene& scene, const RenderOptions& options) {
    if (launched_as_ranks())
        throw Error("started as several MPI ranks, but this raylanes was built without MPI "
                    "(install Open MPI, e.g. scripts/setup.sh, and rebuild; docs/distributed.md)");
    return Frame{render(scene, options), nullptr};
}

int on_error(int code, std::string& /*message*/, bool& print) {
    print = rank() == 0;
    return code;
}

}  // namespace rt::app
