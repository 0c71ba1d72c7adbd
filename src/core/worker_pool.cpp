// The process's kept threads (core/worker_pool.h).
#include "core/worker_pool.h"

#include <pthread.h>
#include <signal.h>

#include <algorithm>

namespace rt {
namespace {

/// Blocks every asynchronous signal on the calling thread while it lives; threads started
/// meanwhile inherit that mask, so no such signal is ever delivered to them. The signals of a
/// thread's own faults stay open (blocked, the kernel would kill the process without the
/// handler of a sanitizer or a debugger seeing them).
class AllSignalsBlocked {
public:
    AllSignalsBlocked() {
        sigset_t all;
        sigfillset(&all);
        for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGTRAP}) sigdelset(&all, sig);
        pthread_sigmask(SIG_BLOCK, &all, &old_);
    }
    ~AllSignalsBlocked() { pthread_sigmask(SIG_SETMASK, &old_, nullptr); }
    AllSignalsBlocked(const AllSignalsBlocked&) = delete;
    AllSignalsBlocked& operator=(const AllSignalsBlocked&) = delete;

private:
    sigset_t old_;
};

}  // namespace

WorkerPool::~WorkerPool() {
    {
        const std::lock_guard<std::mutex> lock(mutex_);
        stopping_ = true;
    }
    wake_.notify_all();
    for (std::thread& t : threads_) t.join();
}

template <class Done>
bool WorkerPool::spin_until(const Done& done) {
    const auto until = std::chrono::steady_clock::now() + spin;
    while (!done()) {
        for (int i = 0; i < 64; ++i) __builtin_ia32_pause();  // the spin-wait hint: a few hundred ns
        if (std::chrono::steady_clock::now() >= until) return done();
    }
    return true;
}

void WorkerPool::start_threads(int count) {
    if (int(threads_.size()) >= count - 1) return;
    const AllSignalsBlocked held;
    while (int(threads_.size()) < count - 1) {
        try {
            const int index = int(threads_.size()) + 1;
            threads_.emplace_back([this, index, seen = generation_.load()] { loop(index, seen); });
        } catch (...) {
            break;  // no more threads (std::system_error): the ones there share the work
        }
    }
}

void WorkerPool::prepare(int count) {
    std::unique_lock<std::mutex> use(in_use_, std::try_to_lock);
    if (!use.owns_lock() || count < 2) return;
    {
        const std::lock_guard<std::mutex> lock(mutex_);
        start_threads(count);
        ++prepared_;
    }
    wake_.notify_all();
}

void WorkerPool::run(int count, const std::function<void(int)>& job) {
    if (count <= 1) {  // no helper: the kept threads are neither needed nor woken
        job(0);
        return;
    }
    std::unique_lock<std::mutex> use(in_use_, std::try_to_lock);
    if (!use.owns_lock()) return run_own_threads(count, job);
    int helpers = 0;
    {
        const std::lock_guard<std::mutex> lock(mutex_);
        start_threads(count);
        helpers = std::min(count - 1, int(threads_.size()));
        job_ = &job;
        wanted_ = helpers + 1;
        running_ = helpers;
        ++generation_;
    }
    wake_.notify_all();
    job(0);
    if (!spin_until([this] { return running_.load(std::memory_order_acquire) == 0; })) {
        std::unique_lock<std::mutex> lock(mutex_);
        done_.wait(lock, [this] { return running_ == 0; });
    }
    const std::lock_guard<std::mutex> lock(mutex_);
    job_ = nullptr;
}

void WorkerPool::run_own_threads(int count, const std::function<void(int)>& job) {
    std::vector<std::thread> pool;
    try {
        for (int t = 1; t < count; ++t) pool.emplace_back(job, t);
    } catch (...) {
        // No more threads (std::system_error): the ones started finish the work.
    }
    job(0);
    for (std::thread& t : pool) t.join();
}

void WorkerPool::loop(int index, std::uint64_t seen) {
    std::uint64_t prepared = 0;
    bool awake = false;  // just ran a job or was prepared: wait awake first
    std::unique_lock<std::mutex> lock(mutex_);
    while (true) {
        if (awake) {
            lock.unlock();
            (void)spin_until([&] {
                return stopping_.load(std::memory_order_relaxed) || generation_.load(std::memory_order_acquire) != seen;
            });
            lock.lock();
        }
        wake_.wait(lock, [&] { return stopping_ || generation_ != seen || prepared_ != prepared; });
        if (stopping_) return;
        awake = true;
        if (prepared_ != prepared) {
            prepared = prepared_;
            if (generation_ == seen) continue;
        }
        seen = generation_;
        if (index >= wanted_) continue;
        const std::function<void(int)>* job = job_;
        lock.unlock();
        (*job)(index);
        lock.lock();
        if (running_.fetch_sub(1, std::memory_order_acq_rel) == 1) done_.notify_all();
    }
}

WorkerPool& worker_pool() {
    // Never destroyed: at exit the kept threads are not woken and joined one by one (each would
    // free its thread-local queues and stack first); exit_group ends them with the process.
    static WorkerPool* pool = new WorkerPool;
    return *pool;
}

}  // namespace rt
