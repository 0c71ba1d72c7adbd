// Names in messages: quoting, shortening, and the nearest valid name for a typo (optimal string alignment distance).
#include "scene/name_suggestions.h"

#include <algorithm>

namespace rt {

namespace {

char lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

/// Whether `prefix`, 3 characters or more, begins `name` (case-insensitively).
bool is_prefix(std::string_view prefix, std::string_view name) {
    if (prefix.size() < 3 || prefix.size() > name.size()) return false;
    for (std::size_t i = 0; i < prefix.size(); ++i)
        if (lower(prefix[i]) != lower(name[i])) return false;
    return true;
}

/// Names longer than this (in bytes) are not compared by edit distance: a typo in such a
/// name is unlikely to be helped by a suggestion, and the comparison is quadratic.
constexpr std::size_t compared_length = 64;

bool is_continuation_byte(char c) { return (static_cast<unsigned char>(c) & 0xC0) == 0x80; }

/// The byte length of the part of `text` a message repeats (all of it, or its first
/// message_excerpt_characters code points), and the text's length in code points.
struct ExcerptCut {
    std::size_t bytes = 0;
    std::size_t characters = 0;
};

ExcerptCut excerpt_cut(std::string_view text) {
    ExcerptCut cut;
    for (std::size_t i = 0; i < text.size(); ++i) {
        if (is_continuation_byte(text[i])) continue;
        if (cut.characters == message_excerpt_characters) cut.bytes = i;
        ++cut.characters;
    }
    if (cut.characters <= message_excerpt_characters) cut.bytes = text.size();
    return cut;
}

/// What follows a shortened excerpt.
std::string excerpt_tail(const ExcerptCut& cut) { return " (" + std::to_string(cut.characters) + " characters)"; }

void append_escaped(std::string& out, std::string_view text) {
    static constexpr char hex[] = "0123456789abcdef";
    for (const char c : text) {
        const auto byte = static_cast<unsigned char>(c);
        switch (c) {
        case '"': out += "\\\""; break;
        case '\\': out += "\\\\"; break;
        case '\b': out += "\\b"; break;
        case '\f': out += "\\f"; break;
        case '\n': out += "\\n"; break;
        case '\r': out += "\\r"; break;
        case '\t': out += "\\t"; break;
        default:
            if (byte < 0x20) {
                out += "\\u00";
                out += hex[byte >> 4];
                out += hex[byte & 15];
            } else {
                out += c;
            }
        }
    }
}

}  // namespace

std::size_t edit_distance(std::string_view a, std::string_view b) {
    // Row i holds the distances between the first i characters of a and the first j of b;
    // a swap looks two rows back, so three rows are kept.
    const std::size_t m = b.size();
    std::vector<std::size_t> before(m + 1), previous(m + 1), current(m + 1);
    for (std::size_t j = 0; j <= m; ++j) previous[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        current[0] = i;
        for (std::size_t j = 1; j <= m; ++j) {
            const std::size_t cost = lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1;
            std::size_t best = std::min({previous[j] + 1, current[j - 1] + 1, previous[j - 1] + cost});
            if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) && lower(a[i - 2]) == lower(b[j - 1]))
                best = std::min(best, before[j - 2] + 1);
            current[j] = best;
        }
        std::swap(before, previous);
        std::swap(previous, current);
    }
    return previous[m];
}

std::string nearest_name(std::string_view wrong, const std::vector<std::string>& candidates) {
    const std::string* best = nullptr;
    std::size_t best_distance = 0;
    for (const std::string& candidate : candidates) {
        // A likely typo changes a third of the name at most (one character for short names),
        // or adds to or cuts a name of 3 or more characters ("fov" for "fov_y").
        const std::size_t allowed = candidate.size() <= 3 ? 1 : std::max<std::size_t>(2, candidate.size() / 3);
        const std::size_t length_difference =
            wrong.size() > candidate.size() ? wrong.size() - candidate.size() : candidate.size() - wrong.size();
        std::size_t distance = 0;
        if (is_prefix(wrong, candidate) || is_prefix(candidate, wrong)) {
            distance = length_difference;  // the characters added or cut
        } else {
            // The distance is at least the difference in length.
            if (length_difference > allowed || wrong.size() > compared_length || candidate.size() > compared_length)
                continue;
            distance = edit_distance(wrong, candidate);
            if (distance > allowed) continue;
        }
        if (best == nullptr || distance < best_distance) {
            best = &candidate;
            best_distance = distance;
        }
    }
    return best != nullptr ? *best : std::string();
}

std::string excerpt(std::string_view text) {
    const ExcerptCut cut = excerpt_cut(text);
    if (cut.bytes == text.size()) return std::string(text);
    return std::string(text.substr(0, cut.bytes)) + "..." + excerpt_tail(cut);
}

std::string quote_name(std::string_view name) {
    const ExcerptCut cut = excerpt_cut(name);
    std::string out = "\"";
    append_escaped(out, name.substr(0, cut.bytes));
    if (cut.bytes == name.size()) return out + "\"";
    return out + "...\"" + excerpt_tail(cut);
}

std::string quote_names(const std::vector<std::string>& names) {
    constexpr std::size_t listed = 12;
    std::string out;
    for (std::size_t i = 0; i < names.size() && i < listed; ++i) {
        if (!out.empty()) out += ", ";
        out += quote_name(names[i]);
    }
    if (names.size() > listed) out += ", ... and " + std::to_string(names.size() - listed) + " more";
    return out;
}

}  // namespace rt
