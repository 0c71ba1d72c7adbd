// Small text helpers for messages and reports.
#pragma once

#include <cstddef>
#include <string>

namespace rt {

/// "1 leaf", "3 leaves": `n` followed by the singular or plural noun.
[[nodiscard]] inline std::string count_of(std::size_t n, const char* one, const char* many) {
    return std::to_string(n) + " " + (n == 1 ? one : many);
}

}  // namespace rt
