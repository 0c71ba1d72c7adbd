// Distributed rendering: one frame shared by the ranks of an MPI job (docs/distributed.md).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "render/renderer.h"

namespace rt::app {

/// Whether mpirun started this process as one of several ranks, read from the environment
/// (OMPI_COMM_WORLD_SIZE, or PMI_SIZE) without any MPI call. A plain run, or `mpirun -n 1`, is not.
[[nodiscard]] bool launched_as_ranks();

/// The process's MPI session, for main(): MPI is initialised only when launched_as_ranks()
/// (and only in a build with MPI); finalised at the end of its scope.
class MpiSession {
public:
    MpiSession();
    ~MpiSession();
    MpiSession(const MpiSession&) = delete;
    MpiSession& operator=(const MpiSession&) = delete;
};

/// This process's rank, 0 when not distributed.
[[nodiscard]] int rank();
/// Whether this process writes the outputs (rank 0, or the only process).
[[nodiscard]] inline bool is_root() { return rank() == 0; }

/// A rendered frame: on rank 0 the whole image and the counters of every rank; `seconds` is the
/// frame's wall time (every rank rendering, then the gather). `distributed` is the per-rank
/// stats block ("distributed" in --stats), null in a single process. Other ranks get an empty image.
struct Frame {
    RenderResult result;
    nlohmann::ordered_json distributed;
};

/// Renders `scene` with `options`: in one process exactly render(); under mpirun, every rank
/// (after agreeing that each one loaded the same frame without error) takes tiles from a shared
/// counter and rank 0 gathers them. Throws rt::Error when another rank failed before rendering.
[[nodiscard]] Frame render_frame(const Scene& scene, const RenderOptions& options);

/// For the CLI's error handler: turns an error of this rank into the job's outcome. Sets
/// `message` to the one message to print and `print` to whether this rank prints it; returns
/// the exit code. Before the frame is rendered, all ranks agree on one error (the lowest
/// failing rank's); while rendering, an error ends the whole job (MPI_Abort) after printing.
[[nodiscard]] int on_error(int code, std::string& message, bool& print);

}  // namespace rt::app
