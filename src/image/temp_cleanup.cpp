// Signal cleanup of temporary files: a fixed-size registry an async-signal-safe handler walks (docs/security.md).
#include "image/temp_cleanup.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstring>
#include <mutex>

namespace rt {

namespace {

/// One temporary file the handler must remove: unlinkat(dir_fd, name). `state` is 0 (free),
/// 1 (being filled) or 2 (live); the handler only reads slots in state 2.
struct TempSlot {
    std::atomic<int> state{0};
    int dir_fd = -1;
    char name[256] = {};
};

std::array<TempSlot, max_registered_temps> temp_slots;
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs lock-free atomics");

/// Async-signal-safe: unlinks every live temporary file, then dies of `sig` with its default
/// action, so the exit status still says "killed by signal".
void remove_temps_and_reraise(int sig) {
    for (TempSlot& slot : temp_slots)
        if (slot.state.load(std::memory_order_acquire) == 2) ::unlinkat(slot.dir_fd, slot.name, 0);
    ::signal(sig, SIG_DFL);
    ::raise(sig);  // blocked until this handler returns, then delivered with the default action
}

/// Installs the handler once for each cleanup signal that is not ignored: a signal the parent
/// set to SIG_IGN (nohup, a background job's SIGINT) stays ignored.
void install_cleanup_handler() {
    static std::once_flag once;
    std::call_once(once, [] {
        struct sigaction action {};
        action.sa_handler = remove_temps_and_reraise;
        sigemptyset(&action.sa_mask);
        for (int sig : cleanup_signals) sigaddset(&action.sa_mask, sig);
        for (int sig : cleanup_signals) {
            struct sigaction old {};
            if (::sigaction(sig, nullptr, &old) != 0) continue;
            if (old.sa_handler == SIG_IGN) continue;
            ::sigaction(sig, &action, nullptr);
        }
    });
}

}  // namespace

SignalsHeld::SignalsHeld() {
    sigset_t set;
    sigemptyset(&set);
    for (int sig : cleanup_signals) sigaddset(&set, sig);
    ::pthread_sigmask(SIG_BLOCK, &set, &old_);
}

SignalsHeld::~SignalsHeld() { ::pthread_sigmask(SIG_SETMASK, &old_, nullptr); }

int register_temp(int dir_fd, const std::string& name) {
    install_cleanup_handler();
    for (std::size_t i = 0; i < temp_slots.size(); ++i) {
        int expected = 0;
        if (!temp_slots[i].state.compare_exchange_strong(expected, 1, std::memory_order_acq_rel)) continue;
        temp_slots[i].dir_fd = dir_fd;
        const std::size_t n = std::min(name.size(), sizeof temp_slots[i].name - 1);
        std::memcpy(temp_slots[i].name, name.data(), n);
        temp_slots[i].name[n] = '\0';
        temp_slots[i].state.store(2, std::memory_order_release);
        return int(i);
    }
    return -1;
}

void release_temp(int slot) {
    if (slot >= 0) temp_slots[std::size_t(slot)].state.store(0, std::memory_order_release);
}

}  // namespace rt
