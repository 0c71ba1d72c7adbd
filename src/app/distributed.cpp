// Distributed rendering from the executable's side: one process renders alone; under mpirun the MPI module raylanes_mpi.so is opened and does the rest (docs/distributed.md).
#include <cstdlib>
#include <string>

#include "app/distributed.h"
#include "app/distributed_module.h"
#include "core/error.h"
#include "core/module.h"

namespace rt::app {
namespace {

RenderResult host_render(const Scene& scene, const RenderOptions& options) { return render(scene, options); }
SceneData host_make_scene_data(const Scene& scene, int threads) { return make_scene_data(scene, threads); }

const DistributedHost host{host_render, host_make_scene_data, simd::isa_name};

/// The module's table once MpiSession opened it (only when launched_as_ranks()).
const DistributedModule* module = nullptr;
/// Why the module is not there, for the error of a distributed run.
std::string module_missing;

/// Opens raylanes_mpi.so; null (and module_missing set) when it cannot be used.
const DistributedModule* open_module() {
#ifdef RT_HAVE_MPI_MODULE
    std::string error;
    // RTLD_GLOBAL: Open MPI's own plug-ins (mca_*.so) resolve symbols of libmpi and libopen-pal.
    const auto entry = reinterpret_cast<DistributedEntry>(
        module_symbol("raylanes_mpi.so", distributed_entry_symbol, true, error));
    const DistributedModule* m = entry != nullptr ? entry(&host, distributed_module_version) : nullptr;
    if (m == nullptr)
        module_missing = "started as several MPI ranks, but the MPI module of raylanes could not be loaded: " +
                         (entry == nullptr ? error : "raylanes_mpi.so is from another build of raylanes");
    return m;
#else
    module_missing = "started as several MPI ranks, but this raylanes was built without MPI "
                     "(install Open MPI, e.g. scripts/setup.sh, and rebuild; docs/distributed.md)";
    return nullptr;
#endif
}

}  // namespace

MpiSession::MpiSession() {
    if (!launched_as_ranks()) return;
    module = open_module();
    if (module != nullptr) module->start();
}

MpiSession::~MpiSession() {
    if (module != nullptr) module->finish();
}

int rank() {
    if (module != nullptr) return module->rank();
    // Without MPI the launcher's environment is the only way to know who prints the error.
    for (const char* name : {"OMPI_COMM_WORLD_RANK", "PMI_RANK"}) {
        const char* v = std::getenv(name);
        if (v != nullptr && launched_as_ranks()) return std::atoi(v);
    }
    return 0;
}

Frame render_frame(const Scene& scene, const RenderOptions& options) {
    if (module != nullptr) return module->render_frame(scene, options);
    if (launched_as_ranks()) throw Error(module_missing);
    return Frame{render(scene, options), nullptr};
}

int on_error(int code, std::string& message, bool& print) {
    if (module != nullptr) return module->on_error(code, message, print);
    print = rank() == 0;
    return code;
}

}  // namespace rt::app
