// Throughput of the distributed tile dispenser (MpiTileCounter): tile requests per second over all ranks.
// Run: mpirun -n R build/release/raylanes_mpi_dispatch_bench [REQUESTS] [THREADS]   (docs/distributed.md)
#include <mpi.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include "app/mpi_tile_counter.h"

int main(int argc, char** argv) {
    int provided = 0;
    MPI_Init_thread(&argc, &argv, MPI_THREAD_SERIALIZED, &provided);
    int rank = 0, size = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    const int requests = argc > 1 ? std::atoi(argv[1]) : 200000;
    const int threads = argc > 2 ? std::atoi(argv[2]) : 1;
    std::vector<long> taken(std::size_t(threads), 0);
    double seconds = 0;
    {
        rt::app::MpiTileCounter counter(MPI_COMM_WORLD);  // ends with a barrier
        const auto t0 = std::chrono::steady_clock::now();
        std::vector<std::thread> pool;
        for (int t = 0; t < threads; ++t)
            pool.emplace_back([&, t] {
                while (counter.next() < requests) ++taken[std::size_t(t)];
            });
        for (std::thread& t : pool) t.join();
        MPI_Barrier(MPI_COMM_WORLD);
        seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    long mine = 0, all = 0;
    for (long n : taken) mine += n;
    MPI_Reduce(&mine, &all, 1, MPI_LONG, MPI_SUM, 0, MPI_COMM_WORLD);
    if (rank == 0)
        std::printf("ranks %d x threads %d: %ld requests in %.3f s = %.0f requests/s (%.2f us each)\n", size, threads, all,
                    seconds, double(all) / seconds, seconds / double(all) * 1e6);
    MPI_Finalize();
    return 0;
}
