// Fuzz target helpers: a private scratch folder for files the code under test reads.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>

namespace rt::fuzz {

/// A folder made once per process under $TMPDIR (the ctest points it into its scratch folder).
inline const std::string& scratch_dir() {
    static const std::string dir = [] {
        const char* tmp = std::getenv("TMPDIR");
        std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/raylanes-fuzz-XXXXXX";
        if (!mkdtemp(pattern.data())) throw std::runtime_error("fuzz: cannot create " + pattern);
        return pattern;
    }();
    return dir;
}

/// Replaces the file `name` in scratch_dir() with `bytes`; returns its path.
inline std::string write_scratch_file(const std::string& name, const char* bytes, std::size_t size) {
    const std::string path = scratch_dir() + "/" + name;
    // A new file each time: ext4 flushes a file truncated and rewritten in place when it is
    // closed (auto_da_alloc), which made every run wait for the disk.
    std::remove(path.c_str());
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes, static_cast<std::streamsize>(size));
    if (!out.flush()) throw std::runtime_error("fuzz: cannot write " + path);
    return path;
}

}  // namespace rt::fuzz
