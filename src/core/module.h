// Optional parts of raylanes built as shared modules next to the executable, opened with dlopen on first use (docs/design-notes.md, "Optional libraries as modules").
#pragma once

#include <string>

namespace rt {

/// The folder of the running executable (from /proc/self/exe), ending in '/'; empty if unknown.
[[nodiscard]] std::string executable_folder();

/// A symbol of the module `file_name` in executable_folder(), opened once per process
/// (RTLD_NOW; RTLD_GLOBAL when `global`, for libraries whose own plug-ins need the
/// module's libraries' symbols). Null when the module cannot be opened or lacks `symbol`;
/// then `error` holds one line saying why (dlerror's text, which names the file).
[[nodiscard]] void* module_symbol(const std::string& file_name, const char* symbol, bool global, std::string& error);

}  // namespace rt
