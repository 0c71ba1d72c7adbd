// raylanes: the executable's entry point.
#include <string>
#include <vector>

#include "app/cli.h"
#include "app/distributed.h"

int main(int argc, char** argv) {
    const rt::app::MpiSession mpi;  // MPI only when mpirun started several ranks (docs/distributed.md)
    return rt::app::run(std::vector<std::string>(argv + 1, argv + argc));
}
