// Threads kept alive for the whole process, shared by the renderer and the PNG encoder: a frame or an encode does not pay for starting threads.
#pragma once

#include <atomic>
#include <chrono>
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

    /// Says a run(count) is about to come: starts the threads it needs, if they are not there
    /// yet, and wakes them to wait for it awake (for up to `spin`), so the wake-up overlaps the
    /// caller's own set-up (a frame's BVH build) instead of delaying the first tiles. Does nothing
    /// when another caller uses the pool.
    void prepare(int count);

    /// How long a kept thread waits awake for the next job after one (or after prepare()), and a
    /// caller for the last of its helpers, before sleeping on the condition variable: waking a
    /// sleeping thread costs tens of microseconds in a VM, a tenth of a 2 ms frame's share of two
    /// threads (docs/benchmarks.md, "Small frames and two threads, session 9").
    static constexpr std::chrono::microseconds spin{300};

private:
    static void run_own_threads(int count, const std::function<void(int)>& job);
    void start_threads(int count);
    void loop(int index, std::uint64_t seen);
    /// Waits awake, for up to `spin`, until `done()`; returns done().
    template <class Done>
    static bool spin_until(const Done& done);

    std::mutex in_use_;  ///< held by the caller using the pool
    std::mutex mutex_;   ///< guards everything below; the atomics are also read without it
    std::condition_variable wake_, done_;
    std::vector<std::thread> threads_;  ///< threads_[i] runs job index i + 1
    const std::function<void(int)>* job_ = nullptr;
    std::atomic<std::uint64_t> generation_{0};  ///< one more per run()
    std::uint64_t prepared_ = 0;                ///< one more per prepare()
    int wanted_ = 0;
    std::atomic<int> running_{0};
    std::atomic<bool> stopping_{false};
};

/// The process's pool (made on first use, its threads on the first run() that needs them), never
/// destroyed: its threads end with the process.
[[nodiscard]] WorkerPool& worker_pool();

}  // namespace rt
