// rt::Error: the one exception type; its message is the whole one-line diagnostic.
#pragma once

#include <stdexcept>
#include <string>

namespace rt {

/// A user-facing failure. `what()` is the complete message after "raylanes: error: ",
/// e.g. "scenes/a.json:12:7: objects[3].radius must be > 0, got -1".
/// `exit_code` is 2 for bad usage or a bad scene, 1 for failures while rendering or writing.
class Error : public std::runtime_error {
public:
    explicit Error(const std::string& message, int exit_code = 2)
        : std::runtime_error(message), exit_code_(exit_code) {}
    [[nodiscard]] int exit_code() const { return exit_code_; }

private:
    int exit_code_;
};

}  // namespace rt
