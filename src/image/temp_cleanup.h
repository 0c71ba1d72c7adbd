// Signal cleanup of temporary files: a fixed-size registry an async-signal-safe handler walks (docs/security.md).
#pragma once

#include <signal.h>

#include <array>
#include <cstddef>
#include <string>

namespace rt {

/// The signals whose arrival removes every registered temporary file before the process dies of
/// them with their default action (the exit status still says "killed by signal").
inline constexpr std::array<int, 6> cleanup_signals = {SIGHUP, SIGINT, SIGQUIT, SIGTERM, SIGPIPE, SIGXFSZ};

/// How many temporary files can be registered at once.
inline constexpr std::size_t max_registered_temps = 64;

/// Registers the file `name` in the folder open as `dir_fd` for removal (unlinkat) should a
/// cleanup signal arrive; installs the handler on first use for each cleanup signal not ignored
/// (a signal set to SIG_IGN, as by nohup, stays ignored). Returns the slot, or -1 when all
/// max_registered_temps slots are taken. `dir_fd` must stay open until release_temp.
[[nodiscard]] int register_temp(int dir_fd, const std::string& name);

/// Forgets `slot` (no-op for -1). Call after the file was renamed or unlinked, not before.
void release_temp(int slot);

/// Blocks the cleanup signals in the calling thread for its lifetime, e.g. between creating a
/// file and registering it (once a render has finished, the writing thread is the only one).
class SignalsHeld {
public:
    SignalsHeld();
    ~SignalsHeld();
    SignalsHeld(const SignalsHeld&) = delete;
    SignalsHeld& operator=(const SignalsHeld&) = delete;

private:
    sigset_t old_;
};

}  // namespace rt
