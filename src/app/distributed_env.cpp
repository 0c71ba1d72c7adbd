// The launcher's environment: whether mpirun started this process as one of several ranks.
#include <cstdlib>

#include "app/distributed.h"

namespace rt::app {

bool launched_as_ranks() {
    // Open MPI's mpirun sets OMPI_COMM_WORLD_SIZE; PMI launchers (MPICH's hydra, Slurm) PMI_SIZE.
    for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}) {
        const char* v = std::getenv(name);
        if (v != nullptr && std::atoi(v) > 1) return true;
    }
    return false;
}

}  // namespace rt::app
