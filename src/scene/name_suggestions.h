// Names in messages: quoting, and the nearest valid name for a typo (optimal string alignment distance).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace rt {

/// Edit distance counting insertions, deletions, substitutions and swaps of adjacent
/// characters (so "sampels" is 1 away from "samples"); ASCII letters compare case-insensitively.
[[nodiscard]] std::size_t edit_distance(std::string_view a, std::string_view b);

/// The candidate nearest to `wrong` if it is close enough to be a likely typo, else "".
/// Ties go to the earlier candidate.
[[nodiscard]] std::string nearest_name(std::string_view wrong, const std::vector<std::string>& candidates);

/// `name` in double quotes, with `"` and `\` escaped: "red".
[[nodiscard]] std::string quote_name(std::string_view name);

/// The names quoted and comma-separated: "a", "b", "c".
[[nodiscard]] std::string quote_names(const std::vector<std::string>& names);

}  // namespace rt
