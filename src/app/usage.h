// The CLI's help texts and option lists: one table per command, so help and "did you mean" agree.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/error.h"

namespace rt::app {

/// The commands, in the order `raylanes --help` lists them.
[[nodiscard]] const std::vector<std::string>& command_names();

/// `raylanes COMMAND --help`: what the command does, every option with its values and default,
/// the default output name, the exit codes. "" gives the overview (`raylanes --help`).
[[nodiscard]] std::string command_usage(std::string_view command);

/// The error for an option `command` does not know: the nearest known option when it is a
/// likely typo or a common alias (`--spp` -> `--samples`), and where to read the usage.
[[nodiscard]] Error unknown_option(std::string_view command, const std::string& option);

/// `text` as a decimal integer in lo..hi, all of it; else rt::Error(2):
/// "FLAG: expected an integer in LO..HI, got 'TEXT'". Every command's integer options use it.
[[nodiscard]] long long parse_integer(const std::string& flag, const std::string& text, long long lo, long long hi);

/// The error for an unknown command, suggesting the nearest command.
[[nodiscard]] Error unknown_command(const std::string& command);

}  // namespace rt::app
