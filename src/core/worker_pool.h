// Threads kept alive for the whole process, shared by the renderer and the PNG encoder: a frame or an encode does not pay for starting threads.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace rt {

/// A fixed set of threads that run one job at a time. Each kept thread keeps its thread_local
/// data (the wavefront queues of render/wavefront.h) and its malloc arena warm, so the second
/// frame of a benchmark, or the PNG encode after a render, does not first-touch them again.
/// One caller uses the pool at a time; a caller that finds it busy (another thread, or a job
/// that itself asks for threads) starts threads of its own, as if there were no pool.
/// The kept threads block every asynchronous signal from birth (image/temp_cleanup.h: a SIGTERM
/// is then taken by the thread that writes the outputs, never by an idle worker).
class WorkerPool {
public:
    WorkerPool() = default;
    ~WorkerPool();
    WorkerPool(const WorkerPool&) = delete;
    WorkerPool& operator=(const WorkerPool&) = delete;

    /// Runs job(0) on the caller and job(1) .. job(count - 1) on other threads, and returns when
    /// all have returned. `job` must not throw. With fewer threads than asked (the system gave no
    /// more), the jobs not started are skipped: callers share work through a counter.
    void run(int count, const std::function<void(int)>& job);

private:
    static void run_own_threads(int count, const std::function<void(int)>& job);
    void loop(int index, std::uint64_t seen);

    std::mutex in_use_;  ///< held by the caller using the pool
    std::mutex mutex_;   ///< guards everything below
    std::condition_variable wake_, done_;
    std::vector<std::thread> threads_;  ///< threads_[i] runs job index i + 1
    const std::function<void(int)>* job_ = nullptr;
    std::uint64_t generation_ = 0;  ///< one more per run()
    int wanted_ = 0, running_ = 0;
    bool stopping_ = false;
};

/// The process's pool (made on first use, its threads on the first run() that needs them).
[[nodiscard]] WorkerPool& worker_pool();

}  // namespace rt
