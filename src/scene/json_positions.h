// JSON with source positions: nlohmann's DOM (comments allowed) plus the line:column of every value and key.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <unordered_map>

#include <nlohmann/json.hpp>

namespace rt {

/// A place in source text. Both 1-based; a line ends at LF, CRLF or a lone CR; a column
/// counts UTF-8 code points (a tab is one).
struct TextPosition {
    int line = 1;
    int column = 1;
};

/// A parsed JSON document that remembers where each value and each object key starts.
/// Objects keep the file's key order. Positions are keyed by the address of a value inside
/// `root`, which is why a document can be neither copied nor moved.
class JsonDocument {
public:
    /// Parses `text` (`//` and `/* */` comments allowed). Throws rt::Error (exit code 2)
    /// "FILE:LINE:COL: ..." for an empty text, malformed JSON (what the parser expected, text
    /// after the top-level value included), a NUL byte, duplicate keys at any depth and values
    /// nested deeper than 256 levels; `file` names the text in those messages. Reads nothing
    /// outside `text`, whatever it holds.
    JsonDocument(std::string_view text, const std::string& file);
    JsonDocument(const JsonDocument&) = delete;
    JsonDocument& operator=(const JsonDocument&) = delete;

    [[nodiscard]] const nlohmann::ordered_json& root() const { return root_; }
    /// Where `value` (a value inside root()) starts.
    [[nodiscard]] TextPosition value_position(const nlohmann::ordered_json& value) const;
    /// Where the key naming `member` (an object member inside root()) starts; the value's
    /// own position for array elements and the root.
    [[nodiscard]] TextPosition key_position(const nlohmann::ordered_json& member) const;

private:
    friend class PositionScanner;
    struct Positions {
        TextPosition value, key;  ///< `key` equals `value` for array elements and the root
    };
    nlohmann::ordered_json root_;
    std::unordered_map<const nlohmann::ordered_json*, Positions> positions_;
};

/// The path of member `key` of the value at `parent`, as messages show it: "camera.fov_y",
/// "materials[\"my glass\"]" for keys that are not identifiers, "camera" under the root ("").
[[nodiscard]] std::string member_path(const std::string& parent, std::string_view key);

/// The path of element `index` of the array at `parent`: "objects[3]".
[[nodiscard]] std::string element_path(const std::string& parent, std::size_t index);

/// The line and column of byte `offset` of `text` (an offset past the end is the end).
[[nodiscard]] TextPosition position_of_offset(std::string_view text, std::size_t offset);

}  // namespace rt
