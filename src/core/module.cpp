// Opening raylanes' own shared modules from the executable's folder with dlopen.
#include "core/module.h"

#include <dlfcn.h>
#include <unistd.h>

#include <climits>

namespace rt {

std::string executable_folder() {
    char path[PATH_MAX];
    const ssize_t n = readlink("/proc/self/exe", path, sizeof path - 1);
    if (n <= 0) return {};
    const std::string exe(path, std::size_t(n));
    const std::size_t slash = exe.rfind('/');
    return slash == std::string::npos ? std::string() : exe.substr(0, slash + 1);
}

void* module_symbol(const std::string& file_name, const char* symbol, bool global, std::string& error) {
    const std::string folder = executable_folder();
    if (folder.empty()) {
        error = "the folder of the raylanes executable is unknown (/proc/self/exe), so " + file_name + " cannot be found";
        return nullptr;
    }
    const std::string path = folder + file_name;
    // dlopen counts references: opening an open module again returns the same handle.
    void* handle = dlopen(path.c_str(), RTLD_NOW | (global ? RTLD_GLOBAL : RTLD_LOCAL));
    if (handle == nullptr) {
        const char* why = dlerror();
        error = why != nullptr ? why : path + ": cannot be opened";
        return nullptr;
    }
    void* address = dlsym(handle, symbol);
    if (address == nullptr) {
        error = path + ": has no symbol " + symbol + " (a module of another raylanes build?)";
        return nullptr;
    }
    error.clear();
    return address;
}

}  // namespace rt
