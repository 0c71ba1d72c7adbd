// Typed access to a positioned JSON document: every wrong key, type or range is an rt::Error at its line:column.
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/float3.h"
#include "scene/json_positions.h"

namespace rt {

/// One value of a document and its path as messages show it ("objects[3].radius"; "" for the root).
struct JsonNode {
    const nlohmann::ordered_json* value = nullptr;
    std::string path;
};

/// Reads values out of a JsonDocument, checking each. Every failure throws rt::Error (exit
/// code 2) with the message "FILE:LINE:COL: PATH what is wrong", LINE:COL being where the
/// offending value starts (the key, for an unknown key; the enclosing object, for a missing key).
class JsonReader {
public:
    /// `file` names the document in messages; `doc` must outlive the reader.
    JsonReader(const JsonDocument& doc, std::string file) : doc_(doc), file_(std::move(file)) {}

    [[nodiscard]] const std::string& file() const { return file_; }
    [[nodiscard]] JsonNode root() const { return {&doc_.root(), ""}; }

    /// Throws "FILE:LINE:COL: message" at the start of `at`.
    [[noreturn]] void fail(const JsonNode& at, const std::string& message) const;
    /// Throws "FILE:LINE:COL: message" at the key naming the member `at`.
    [[noreturn]] void fail_at_key(const JsonNode& at, const std::string& message) const;
    /// Throws "FILE:LINE:COL: PATH REQUIREMENT, got VALUE", e.g. "objects[3].radius must be > 0, got -1".
    [[noreturn]] void fail_value(const JsonNode& at, std::string_view requirement) const;

    /// Requires an object, else "PATH must be an object, got ...".
    void expect_object(const JsonNode& node) const;
    /// Requires an object whose every key is in `required` or `optional` ("PATH.KEY: unknown key;
    /// did you mean ...?", at the first unknown key) and which has every `required` key
    /// ("PATH.KEY: missing required key", at the object).
    void check_keys(const JsonNode& object, std::initializer_list<std::string_view> required,
                    std::initializer_list<std::string_view> optional) const;
    /// Member `key` of an object; "PATH.KEY: missing required key" when it is absent.
    [[nodiscard]] JsonNode member(const JsonNode& object, std::string_view key) const;
    /// Member `key` of an object, if present.
    [[nodiscard]] std::optional<JsonNode> find(const JsonNode& object, std::string_view key) const;
    /// The members of an object in file order, as (key, value).
    [[nodiscard]] std::vector<std::pair<std::string, JsonNode>> members(const JsonNode& object) const;

    /// Requires an array; returns its length.
    [[nodiscard]] std::size_t array_size(const JsonNode& node) const;
    /// Element `index` (< array_size) of an array.
    [[nodiscard]] JsonNode element(const JsonNode& array, std::size_t index) const;

    /// A number that is finite as a 32-bit float, rounded to float.
    [[nodiscard]] float number(const JsonNode& node) const;
    /// A number() > 0.
    [[nodiscard]] float positive(const JsonNode& node) const;
    /// A number() >= 0.
    [[nodiscard]] float non_negative(const JsonNode& node) const;
    /// An integer in lo..hi. A number with a fractional part is rejected; 3.0 is 3.
    [[nodiscard]] std::int64_t integer(const JsonNode& node, std::int64_t lo, std::int64_t hi) const;
    [[nodiscard]] bool boolean(const JsonNode& node) const;
    [[nodiscard]] std::string string(const JsonNode& node) const;
    /// The index in `options` of a string that must be one of them (with a suggestion if not).
    [[nodiscard]] std::size_t choice(const JsonNode& node, const std::vector<std::string>& options) const;
    /// An array of exactly 3 number()s.
    [[nodiscard]] Float3 float3(const JsonNode& node) const;
    /// A float3() whose elements are all >= 0: a colour, intensity or coefficient.
    [[nodiscard]] Float3 colour(const JsonNode& node) const;

    /// How a value reads after "got": `-1`, `string "abc"`, `array of 2 elements`, `object`.
    [[nodiscard]] static std::string describe(const nlohmann::ordered_json& value);

private:
    [[noreturn]] void fail_at(TextPosition at, const std::string& message) const;

    const JsonDocument& doc_;
    std::string file_;
};

}  // namespace rt
