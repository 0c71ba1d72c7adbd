// Typed access to a positioned JSON document: every wrong key, type or range is an rt::Error at its line:column.
#include "scene/json_reader.h"

#include <cmath>
#include <limits>

#include "core/error.h"
#include "scene/name_suggestions.h"

namespace rt {

using nlohmann::ordered_json;

namespace {

/// The smallest magnitude that rounds to infinity as a float: FLT_MAX plus half an ulp.
constexpr double float_overflow = 0x1.ffffffp127;

std::vector<std::string> to_strings(std::initializer_list<std::string_view> names) {
    return {names.begin(), names.end()};
}

}  // namespace

void JsonReader::fail_at(TextPosition at, const std::string& message) const {
    throw Error(file_ + ":" + std::to_string(at.line) + ":" + std::to_string(at.column) + ": " + message);
}

void JsonReader::fail(const JsonNode& at, const std::string& message) const {
    fail_at(doc_.value_position(*at.value), message);
}

void JsonReader::fail_at_key(const JsonNode& at, const std::string& message) const {
    fail_at(doc_.key_position(*at.value), message);
}

void JsonReader::fail_value(const JsonNode& at, std::string_view requirement) const {
    fail(at, at.path + " " + std::string(requirement) + ", got " + describe(*at.value));
}

std::string JsonReader::describe(const ordered_json& value) {
    switch (value.type()) {
    case ordered_json::value_t::null: return "null";
    case ordered_json::value_t::boolean: return std::string("boolean ") + (value.get<bool>() ? "true" : "false");
    case ordered_json::value_t::string: return "string " + quote_name(value.get_ref<const std::string&>());
    case ordered_json::value_t::array:
        return "array of " + std::to_string(value.size()) + (value.size() == 1 ? " element" : " elements");
    case ordered_json::value_t::object: return "object";
    default: return value.dump();  // numbers as JSON writes them: -1, 0.5, 1e+39
    }
}

void JsonReader::expect_object(const JsonNode& node) const {
    if (!node.value->is_object()) fail_value(node, "must be an object");
}

void JsonReader::check_keys(const JsonNode& object, std::initializer_list<std::string_view> required,
                            std::initializer_list<std::string_view> optional) const {
    expect_object(object);
    std::vector<std::string> valid = to_strings(required);
    valid.insert(valid.end(), optional.begin(), optional.end());
    for (const auto& [key, value] : members(object)) {
        bool known = false;
        for (const std::string& name : valid) known = known || name == key;
        if (known) continue;
        const std::string nearest = nearest_name(key, valid);
        fail_at_key(value, value.path + ": unknown key; " +
                               (nearest.empty() ? "valid keys are " + quote_names(valid)
                                                : "did you mean " + quote_name(nearest) + "?"));
    }
    for (const std::string_view key : required) (void)member(object, key);
}

JsonNode JsonReader::member(const JsonNode& object, std::string_view key) const {
    std::optional<JsonNode> found = find(object, key);
    if (!found) fail(object, member_path(object.path, key) + ": missing required key");
    return *std::move(found);
}

std::optional<JsonNode> JsonReader::find(const JsonNode& object, std::string_view key) const {
    expect_object(object);
    const auto it = object.value->find(key);
    if (it == object.value->end()) return std::nullopt;
    return JsonNode{&*it, member_path(object.path, key)};
}

std::vector<std::pair<std::string, JsonNode>> JsonReader::members(const JsonNode& object) const {
    expect_object(object);
    std::vector<std::pair<std::string, JsonNode>> out;
    for (auto it = object.value->begin(); it != object.value->end(); ++it)
        out.emplace_back(it.key(), JsonNode{&it.value(), member_path(object.path, it.key())});
    return out;
}

std::size_t JsonReader::array_size(const JsonNode& node) const {
    if (!node.value->is_array()) fail_value(node, "must be an array");
    return node.value->size();
}

JsonNode JsonReader::element(const JsonNode& array, std::size_t index) const {
    return {&(*array.value)[index], element_path(array.path, index)};
}

float JsonReader::number(const JsonNode& node) const {
    if (!node.value->is_number()) fail_value(node, "must be a number");
    const double v = node.value->get<double>();
    if (!(std::fabs(v) < float_overflow)) fail_value(node, "must be finite as a 32-bit float");
    return static_cast<float>(v);
}

float JsonReader::positive(const JsonNode& node) const {
    const float v = number(node);
    if (!(v > 0.f)) fail_value(node, "must be > 0");
    return v;
}

float JsonReader::non_negative(const JsonNode& node) const {
    const float v = number(node);
    if (!(v >= 0.f)) fail_value(node, "must be >= 0");
    return v;
}

std::int64_t JsonReader::integer(const JsonNode& node, std::int64_t lo, std::int64_t hi) const {
    const ordered_json& value = *node.value;
    if (!value.is_number()) fail_value(node, "must be an integer");
    bool below = false, above = false;
    std::int64_t v = 0;
    if (value.is_number_unsigned()) {
        const std::uint64_t u = value.get<std::uint64_t>();
        above = u > static_cast<std::uint64_t>(hi);
        v = above ? 0 : static_cast<std::int64_t>(u);
        below = !above && v < lo;
    } else if (value.is_number_integer()) {
        v = value.get<std::int64_t>();
        below = v < lo;
        above = v > hi;
    } else {
        const double d = value.get<double>();
        if (std::floor(d) != d) fail_value(node, "must be an integer");
        below = d < static_cast<double>(lo);
        above = d > static_cast<double>(hi);
        if (!below && !above) v = static_cast<std::int64_t>(d);
    }
    if (below || above) {
        // Bounds that only guard against overflow (an int) are not worth quoting as a range.
        if (hi != std::numeric_limits<int>::max())
            fail_value(node, "must be an integer in " + std::to_string(lo) + ".." + std::to_string(hi));
        fail_value(node, below ? "must be >= " + std::to_string(lo) : "must be <= " + std::to_string(hi));
    }
    return v;
}

bool JsonReader::boolean(const JsonNode& node) const {
    if (!node.value->is_boolean()) fail_value(node, "must be true or false");
    return node.value->get<bool>();
}

std::string JsonReader::string(const JsonNode& node) const {
    if (!node.value->is_string()) fail_value(node, "must be a string");
    return node.value->get<std::string>();
}

std::size_t JsonReader::choice(const JsonNode& node, const std::vector<std::string>& names) const {
    const std::string requirement = "must be " + (names.size() == 1 ? quote_name(names[0]) : "one of " + quote_names(names));
    if (!node.value->is_string()) fail_value(node, requirement);
    const std::string value = node.value->get<std::string>();
    for (std::size_t i = 0; i < names.size(); ++i)
        if (names[i] == value) return i;
    const std::string nearest = nearest_name(value, names);
    fail(node, node.path + " " + requirement + ", got " +
                   (node.value->is_string() ? quote_name(value) : describe(*node.value)) +
                   (nearest.empty() ? "" : "; did you mean " + quote_name(nearest) + "?"));
}

Float3 JsonReader::float3(const JsonNode& node) const {
    if (!node.value->is_array() || node.value->size() != 3) fail_value(node, "must be an array of 3 numbers");
    return {number(element(node, 0)), number(element(node, 1)), number(element(node, 2))};
}

Float3 JsonReader::colour(const JsonNode& node) const {
    if (!node.value->is_array() || node.value->size() != 3) fail_value(node, "must be an array of 3 numbers");
    return {non_negative(element(node, 0)), non_negative(element(node, 1)), non_negative(element(node, 2))};
}

}  // namespace rt
