// The interface between raylanes and its MPI module raylanes_mpi.so (src/app/distributed_mpi.cpp), opened with dlopen only under mpirun (docs/distributed.md).
#pragma once

#include <string>

#include "app/distributed.h"
#include "render/renderer.h"
#include "render/scene_data.h"
#include "simd/isa.h"

namespace rt::app {

/// What the module calls in the executable: the module links MPI and nothing of raylanes.
struct DistributedHost {
    RenderResult (*render)(const Scene& scene, const RenderOptions& options);
    SceneData (*make_scene_data)(const Scene& scene, int threads);
    const char* (*isa_name)(simd::Isa isa);
};

/// What the executable calls in the module; each has the meaning of the function of the same
/// name in app/distributed.h. `start` initialises MPI (MPI_Init_thread), `finish` finalises it.
struct DistributedModule {
    void (*start)();
    void (*finish)();
    int (*rank)();
    Frame (*render_frame)(const Scene& scene, const RenderOptions& options);
    int (*on_error)(int code, std::string& message, bool& print);
};

/// The module's entry point: returns its table, or null when `version` is not the one it was
/// built with (a module of another raylanes build). `host` must outlive the module's use.
using DistributedEntry = const DistributedModule* (*)(const DistributedHost* host, int version);

inline constexpr const char* distributed_entry_symbol = "rt_distributed_module";
/// Bumped whenever DistributedHost, DistributedModule or the types they pass change.
inline constexpr int distributed_module_version = 1;

}  // namespace rt::app
