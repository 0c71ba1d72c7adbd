// JSON with source positions: nlohmann's DOM (comments allowed) plus the line:column of every value and key.
#include "scene/json_positions.h"

#include <algorithm>
#include <vector>

#include "core/error.h"
#include "scene/name_suggestions.h"

namespace rt {

using nlohmann::ordered_json;

namespace {

bool has_bom(std::string_view text) { return text.substr(0, 3) == "\xEF\xBB\xBF"; }

std::string located(const std::string& file, TextPosition at, const std::string& message) {
    return file + ":" + std::to_string(at.line) + ":" + std::to_string(at.column) + ": " + message;
}

/// Line and column of increasing byte offsets, in time linear in the text.
class PositionTracker {
public:
    explicit PositionTracker(std::string_view text) : text_(text), offset_(has_bom(text) ? 3 : 0) {}

    /// The position of byte `target` (clamped to the end); `target` must not decrease.
    TextPosition at(std::size_t target) {
        if (target > text_.size()) target = text_.size();
        for (; offset_ < target; ++offset_) {
            const auto byte = static_cast<unsigned char>(text_[offset_]);
            if (byte == '\n') {
                ++position_.line;
                position_.column = 1;
            } else if ((byte & 0xC0) != 0x80) {  // continuation bytes belong to the code point before
                ++position_.column;
            }
        }
        return position_;
    }

private:
    std::string_view text_;
    std::size_t offset_;
    TextPosition position_;
};

/// Skips whitespace and complete comments from `i`; returns false at an unterminated comment.
bool skip_space(std::string_view text, std::size_t& i) {
    while (i < text.size()) {
        const char c = text[i];
        if (c == ' ' || c == '\t' || c == '\n' || c == '\r') {
            ++i;
        } else if (c == '/' && i + 1 < text.size() && text[i + 1] == '/') {
            const std::size_t end = text.find('\n', i);
            i = end == std::string_view::npos ? text.size() : end + 1;
        } else if (c == '/' && i + 1 < text.size() && text[i + 1] == '*') {
            const std::size_t end = text.find("*/", i + 2);
            if (end == std::string_view::npos) return false;
            i = end + 2;
        } else {
            break;
        }
    }
    return true;
}

bool is_delimiter(char c) {
    return c == ',' || c == ':' || c == '[' || c == ']' || c == '{' || c == '}' || c == '"' || c == ' ' ||
           c == '\t' || c == '\n' || c == '\r' || c == '/';
}

/// The offset where the token holding byte `target` starts (`target` itself when it lies in
/// whitespace, a comment or past the end). Tokens: structural characters, strings, and runs
/// of other characters (numbers and literals).
std::size_t token_start(std::string_view text, std::size_t target) {
    std::size_t i = has_bom(text) ? 3 : 0;
    while (skip_space(text, i) && i <= target && i < text.size()) {
        const std::size_t start = i;
        const char c = text[i];
        if (c == '"') {
            ++i;
            while (i < text.size() && text[i] != '"') i += text[i] == '\\' ? 2 : 1;
            if (i >= text.size()) return start;  // unterminated: the rest of the text is this token
            ++i;
        } else if (is_delimiter(c)) {
            ++i;
        } else {
            while (i < text.size() && !is_delimiter(text[i])) ++i;
        }
        if (target < i) return start;
    }
    return target;
}

/// Builds an ordered_json from nlohmann's SAX events and keeps the first parse error.
/// Containers on the stack stay put while their children are filled in, so the pointers hold.
class DomBuilder {
public:
    explicit DomBuilder(ordered_json& root) : root_(root) {}

    bool null() { return put(nullptr); }
    bool boolean(bool v) { return put(v); }
    bool number_integer(ordered_json::number_integer_t v) { return put(v); }
    bool number_unsigned(ordered_json::number_unsigned_t v) { return put(v); }
    bool number_float(ordered_json::number_float_t v, const std::string&) { return put(v); }
    bool string(std::string& v) { return put(std::move(v)); }
    bool binary(ordered_json::binary_t& v) { return put(ordered_json::binary(std::move(v))); }
    bool start_object(std::size_t) { return open(ordered_json::object()); }
    bool start_array(std::size_t) { return open(ordered_json::array()); }
    bool key(std::string& k) {
        key_ = std::move(k);
        return true;
    }
    bool end_object() { return close(); }
    bool end_array() { return close(); }

    template <class Exception>
    bool parse_error(std::size_t position, const std::string&, const Exception& ex) {
        error_position = position;
        error_id = ex.id;
        error_message = ex.what();
        // nlohmann quotes everything it read of the bad token ("last read: '...'"); an
        // unclosed comment or string would put the rest of the file into a one-line error.
        const std::size_t quote = error_message.find("last read: '");
        if (quote != std::string::npos && error_message.size() > quote + 12 + 40) {
            const std::size_t end = error_message.find("'", quote + 12);
            const std::size_t len = end == std::string::npos ? error_message.size() - quote - 12 : end - quote - 12;
            if (len > 40) error_message.replace(quote + 12, len, error_message.substr(quote + 12, 37) + "...");
        }
        return false;
    }

    std::size_t error_position = 0;
    int error_id = 0;
    std::string error_message;

private:
    template <class T>
    ordered_json* insert(T&& v) {
        if (stack_.empty()) {
            root_ = std::forward<T>(v);
            return &root_;
        }
        ordered_json& parent = *stack_.back();
        if (parent.is_array()) {
            parent.push_back(std::forward<T>(v));
            return &parent.back();
        }
        ordered_json& slot = parent[key_];  // a repeated key overwrites; the scanner reports it
        slot = std::forward<T>(v);
        return &slot;
    }
    template <class T>
    bool put(T&& v) {
        insert(std::forward<T>(v));
        return true;
    }
    bool open(ordered_json&& container) {
        stack_.push_back(insert(std::move(container)));
        return true;
    }
    bool close() {
        stack_.pop_back();
        return true;
    }

    ordered_json& root_;
    std::vector<ordered_json*> stack_;
    std::string key_;
};

/// nlohmann's explanation without its "[json.exception...] parse error at line L, column C: ".
std::string parser_explanation(const std::string& what) {
    const std::size_t column = what.find(", column ");
    if (column != std::string::npos) {
        const std::size_t colon = what.find(": ", column);
        if (colon != std::string::npos) return what.substr(colon + 2);
    }
    const std::size_t bracket = what.find("] ");
    return bracket == std::string::npos ? what : what.substr(bracket + 2);
}

bool is_identifier(std::string_view key) {
    if (key.empty()) return false;
    for (std::size_t i = 0; i < key.size(); ++i) {
        const char c = key[i];
        const bool alpha = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
        const bool digit = (c >= '0' && c <= '9') || c == '-';
        if (!alpha && !(digit && i > 0)) return false;
    }
    return true;
}

}  // namespace

/// Walks text that nlohmann accepted, in step with the DOM it built, recording positions.
class PositionScanner {
public:
    PositionScanner(std::string_view text, const std::string& file, JsonDocument& doc)
        : text_(text), file_(file), doc_(doc), tracker_(text), i_(has_bom(text) ? 3 : 0) {}

    void scan(const ordered_json& value, const std::string& path, int depth = 0) {
        skip_space(text_, i_);
        const TextPosition at = tracker_.at(i_);
        if (depth > max_depth)
            throw Error(located(file_, at, "JSON nested deeper than " + std::to_string(max_depth) + " levels"));
        // The key, if any, was recorded just before: keep it and add the value.
        auto [it, fresh] = doc_.positions_.try_emplace(&value, JsonDocument::Positions{at, at});
        if (!fresh) it->second.value = at;
        const char c = text_[i_];
        if (c == '{') {
            ++i_;
            scan_members(value, path, depth);
        } else if (c == '[') {
            ++i_;
            std::size_t index = 0;
            for (;;) {
                skip_space(text_, i_);
                if (text_[i_] == ']') { ++i_; break; }
                if (text_[i_] == ',') { ++i_; continue; }
                scan(value[index], element_path(path, index), depth + 1);
                ++index;
            }
        } else if (c == '"') {
            skip_string();
        } else {
            while (i_ < text_.size() && !is_delimiter(text_[i_])) ++i_;
        }
    }

private:
    void scan_members(const ordered_json& object, const std::string& path, int depth) {
        for (;;) {
            skip_space(text_, i_);
            if (text_[i_] == '}') { ++i_; return; }
            if (text_[i_] == ',') { ++i_; continue; }
            const std::size_t key_start = i_;
            skip_string();
            const std::string_view raw = text_.substr(key_start, i_ - key_start);
            // The raw token is valid JSON by itself; let nlohmann decode any escapes.
            const std::string key = raw.find('\\') == std::string_view::npos
                                        ? std::string(raw.substr(1, raw.size() - 2))
                                        : ordered_json::parse(raw).get<std::string>();
            skip_space(text_, i_);
            ++i_;  // ':'
            const ordered_json& member = object.find(key).value();
            const TextPosition at = tracker_.at(key_start);
            if (!doc_.positions_.try_emplace(&member, JsonDocument::Positions{at, at}).second)
                throw Error(located(file_, at, member_path(path, key) + ": duplicate key " + quote_name(key)));
            scan(member, member_path(path, key), depth + 1);
        }
    }

    void skip_string() {
        ++i_;  // opening quote
        while (text_[i_] != '"') i_ += text_[i_] == '\\' ? 2 : 1;
        ++i_;
    }

    static constexpr int max_depth = 256;  // scenes nest 4 deep; this bounds the recursion

    std::string_view text_;
    const std::string& file_;
    JsonDocument& doc_;
    PositionTracker tracker_;
    std::size_t i_;
};

JsonDocument::JsonDocument(std::string_view text, const std::string& file) {
    DomBuilder builder(root_);
    const bool ok = ordered_json::sax_parse(text, &builder, ordered_json::input_format_t::json,
                                            /*strict=*/true, /*ignore_comments=*/true);
    if (!ok) {
        std::size_t blank_end = 0;
        if (has_bom(text)) blank_end = 3;
        if (skip_space(text, blank_end) && blank_end == text.size())
            throw Error(file + ":1:1: scene file is empty; expected a JSON object");
        // nlohmann counts the characters it read; the last one is where it stopped.
        std::size_t offset = builder.error_position == 0 ? 0 : builder.error_position - 1;
        if (offset > text.size()) offset = text.size();
        std::string explanation = parser_explanation(builder.error_message);
        if (builder.error_id == 406) {
            const std::size_t start = token_start(text, offset);
            std::size_t end = start;
            while (end < text.size() && !is_delimiter(text[end])) ++end;
            throw Error(located(file, position_of_offset(text, start),
                                "number " + std::string(text.substr(start, end - start)) +
                                    " is out of range; numbers must be finite as 32-bit floats"));
        }
        // A token of the wrong kind is reported where it starts; a malformed one (invalid
        // string, literal or number) at the character that broke it.
        if (explanation.find(" - unexpected ") != std::string::npos) offset = token_start(text, offset);
        throw Error(located(file, position_of_offset(text, offset), "invalid JSON: " + explanation));
    }
    // About one value per comma, plus the containers: spare the map its rehashing.
    positions_.reserve(static_cast<std::size_t>(std::count(text.begin(), text.end(), ',')) + 16);
    PositionScanner(text, file, *this).scan(root_, "");
}

TextPosition JsonDocument::value_position(const ordered_json& value) const {
    const auto it = positions_.find(&value);
    return it == positions_.end() ? TextPosition{} : it->second.value;
}

TextPosition JsonDocument::key_position(const ordered_json& member) const {
    const auto it = positions_.find(&member);
    return it == positions_.end() ? TextPosition{} : it->second.key;
}

std::string member_path(const std::string& parent, std::string_view key) {
    if (!is_identifier(key)) return parent + "[" + quote_name(key) + "]";
    return parent.empty() ? std::string(key) : parent + "." + std::string(key);
}

std::string element_path(const std::string& parent, std::size_t index) {
    return parent + "[" + std::to_string(index) + "]";
}

TextPosition position_of_offset(std::string_view text, std::size_t offset) {
    return PositionTracker(text).at(offset);
}

}  // namespace rt
