// The tile dispenser of a distributed frame: one integer on rank 0, advanced by MPI_Fetch_and_op.
#pragma once

#include <mpi.h>

#include <mutex>

namespace rt::app {

/// A shared counter in an MPI window on rank 0. next() atomically returns the counter and adds 1
/// (MPI-3.1, section 11.3.4, MPI_Fetch_and_op under a passive-target lock_all epoch): any rank
/// and thread takes the next tile without a dispatcher thread on rank 0. Calls within a rank are
/// serialised by a mutex (MPI_THREAD_SERIALIZED). Construction and destruction are collective.
class MpiTileCounter {
public:
    explicit MpiTileCounter(MPI_Comm comm) {
        int rank = 0;
        MPI_Comm_rank(comm, &rank);
        MPI_Win_allocate(rank == 0 ? MPI_Aint(sizeof(int)) : 0, sizeof(int), MPI_INFO_NULL, comm, &base_, &win_);
        if (rank == 0) {
            MPI_Win_lock(MPI_LOCK_EXCLUSIVE, 0, 0, win_);
            *base_ = 0;
            MPI_Win_unlock(0, win_);
        }
        MPI_Barrier(comm);
        MPI_Win_lock_all(MPI_MODE_NOCHECK, win_);
    }
    ~MpiTileCounter() {
        MPI_Win_unlock_all(win_);
        MPI_Win_free(&win_);
    }
    MpiTileCounter(const MpiTileCounter&) = delete;
    MpiTileCounter& operator=(const MpiTileCounter&) = delete;

    /// The counter's value before this call's increment.
    int next() {
        const std::lock_guard<std::mutex> lock(mutex_);
        const int one = 1;
        int value = 0;
        MPI_Fetch_and_op(&one, &value, MPI_INT, 0, 0, MPI_SUM, win_);
        MPI_Win_flush(0, win_);
        return value;
    }

private:
    MPI_Win win_ = MPI_WIN_NULL;
    int* base_ = nullptr;
    std::mutex mutex_;
};

}  // namespace rt::app
