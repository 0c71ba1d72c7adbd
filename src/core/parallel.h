// Fork-join on plain threads: run a few tasks at once and wait for all of them (the BVH build's).
#pragma once

#include <algorithm>
#include <cstddef>
#include <thread>
#include <vector>

namespace rt {

/// Runs task(0) .. task(n - 1) at once: the last on this thread, each other on a thread of its
/// own; returns when all are done. n <= 1 runs task(0) here.
template <class Task>
void run_parallel(int n, Task&& task) {
    std::vector<std::thread> threads;
    threads.reserve(std::size_t(std::max(n - 1, 0)));
    for (int t = 0; t + 1 < n; ++t) threads.emplace_back([&task, t] { task(t); });
    task(std::max(n - 1, 0));
    for (std::thread& t : threads) t.join();
}

/// Runs a() and b() at once (a on another thread) if `parallel`, else a() then b().
template <class A, class B>
void fork_join(bool parallel, A&& a, B&& b) {
    if (!parallel) {
        a();
        b();
        return;
    }
    run_parallel(2, [&](int t) {
        if (t == 0) a();
        else b();
    });
}

/// Runs f(part, begin, end) over [0, n) cut into `parts` contiguous chunks, all at once.
template <class F>
void parallel_chunks(std::size_t n, int parts, F&& f) {
    const std::size_t chunk = (n + std::size_t(parts) - 1) / std::size_t(parts);
    run_parallel(parts, [&](int t) { f(t, std::min(n, std::size_t(t) * chunk), std::min(n, std::size_t(t + 1) * chunk)); });
}

}  // namespace rt
