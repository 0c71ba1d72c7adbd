// Names in messages: quoting, shortening, and the nearest valid name for a typo (optimal string alignment distance).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace rt {

/// Edit distance counting insertions, deletions, substitutions and swaps of adjacent
/// characters (so "sampels" is 1 away from "samples"); ASCII letters compare case-insensitively.
/// Time O(|a| |b|), memory O(|b|).
[[nodiscard]] std::size_t edit_distance(std::string_view a, std::string_view b);

/// The candidate nearest to `wrong` if it is close enough to be a likely typo, else "".
/// Ties go to the earlier candidate. Names longer than 64 bytes are only matched as
/// prefixes, so that the time stays linear in the candidates' total length.
[[nodiscard]] std::string nearest_name(std::string_view wrong, const std::vector<std::string>& candidates);

/// How many characters (UTF-8 code points) of a user's string a message repeats.
inline constexpr std::size_t message_excerpt_characters = 60;

/// `text` as a message repeats it: whole if it has at most message_excerpt_characters
/// characters, else its first ones, "..." and its length: `aaaa... (30000 characters)`.
[[nodiscard]] std::string excerpt(std::string_view text);

/// `name` in double quotes, with `"`, `\` and control characters escaped as JSON writes them:
/// "red". A long name is shortened as excerpt() does: "aaaa..." (30000 characters).
[[nodiscard]] std::string quote_name(std::string_view name);

/// The names quoted and comma-separated: "a", "b", "c"; past the 12th, `... and N more`.
[[nodiscard]] std::string quote_names(const std::vector<std::string>& names);

}  // namespace rt
