// JSON with source positions: nlohmann's DOM (comments allowed) plus the line:column of every value and key.
#include "scene/json_positions.h"

#include <algorithm>
#include <cstdint>
#include <unordered_set>
#include <vector>

#include "core/error.h"
#include "scene/name_suggestions.h"

namespace rt {

using nlohmann::ordered_json;

namespace {

/// Values nested deeper than this are an error: scenes nest 4 deep, and the bound keeps the
/// DOM and the scanner's recursion small whatever the file holds.
constexpr std::size_t max_depth = 256;

bool has_bom(std::string_view text) { return text.substr(0, 3) == "\xEF\xBB\xBF"; }

std::string located(const std::string& file, TextPosition at, const std::string& message) {
    return file + ":" + std::to_string(at.line) + ":" + std::to_string(at.column) + ": " + message;
}

/// Line and column of increasing byte offsets, in time linear in the text. A line ends at
/// "\n", "\r\n" or a lone "\r".
class PositionTracker {
public:
    explicit PositionTracker(std::string_view text) : text_(text), offset_(has_bom(text) ? 3 : 0) {}

    /// The position of byte `target` (clamped to the end); `target` must not decrease.
    TextPosition at(std::size_t target) {
        if (target > text_.size()) target = text_.size();
        for (; offset_ < target; ++offset_) {
            const auto byte = static_cast<unsigned char>(text_[offset_]);
            if (byte == '\r' || (byte == '\n' && (offset_ == 0 || text_[offset_ - 1] != '\r'))) {
                ++position_.line;
                position_.column = 1;
            } else if (byte != '\n' && (byte & 0xC0) != 0x80) {  // continuation bytes belong to the code point before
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

/// Skips whitespace and complete comments from `i` exactly as nlohmann's lexer does (a `//`
/// comment ends at "\n" or "\r"); returns false at an unterminated `/*` comment. The text
/// holds no NUL byte (JsonDocument rejects those first), so nothing else ends a comment.
bool skip_space(std::string_view text, std::size_t& i) {
    while (i < text.size()) {
        const char c = text[i];
        if (c == ' ' || c == '\t' || c == '\n' || c == '\r') {
            ++i;
        } else if (c == '/' && i + 1 < text.size() && text[i + 1] == '/') {
            i += 2;
            while (i < text.size() && text[i] != '\n' && text[i] != '\r') ++i;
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

/// Why the DOM builder stopped the parser before the end of a well-formed text.
enum class Stop : std::uint8_t { none, duplicate_key, too_deep };

/// Builds an ordered_json from nlohmann's SAX events and keeps the first parse error. Stops
/// the parser at a key repeated in its object and at a value nested deeper than max_depth:
/// the DOM built so far then matches the text up to that point, where the PositionScanner
/// finds and reports it. Containers on the stack stay put while their children are filled
/// in, so the pointers hold.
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
        if (stack_.back().has_key(k)) {
            stop = Stop::duplicate_key;
            duplicate_key = std::move(k);
            return false;
        }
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
        // unclosed string would put the rest of the file into a one-line error.
        const std::string marker = "last read: '";
        const std::size_t quote = error_message.find(marker);
        if (quote != std::string::npos) {
            const std::size_t from = quote + marker.size();
            std::size_t end = error_message.rfind("'; expected ");
            if (end == std::string::npos || end < from) end = error_message.rfind('\'');
            if (end != std::string::npos && end >= from)
                error_message.replace(from, end - from, excerpt(std::string_view(error_message).substr(from, end - from)));
        }
        return false;
    }

    std::size_t error_position = 0;
    int error_id = 0;
    std::string error_message;
    Stop stop = Stop::none;
    std::string duplicate_key;  ///< the key repeated, when stop is duplicate_key

private:
    /// An open container and, for a large object, its keys (a small one is searched in place).
    struct Open {
        ordered_json* value;
        std::unordered_set<std::string> keys;

        static constexpr std::size_t indexed_from = 8;

        bool has_key(const std::string& k) {
            const auto& members = value->get_ref<const ordered_json::object_t&>();
            if (members.size() < indexed_from)
                return std::any_of(members.begin(), members.end(), [&](const auto& m) { return m.first == k; });
            if (keys.empty())
                for (const auto& m : members) keys.insert(m.first);
            return keys.count(k) != 0;
        }
    };

    /// Appends `v` where the parser is; nullptr (and the parser stops) past max_depth.
    template <class T>
    ordered_json* insert(T&& v) {
        if (stack_.empty()) {
            root_ = std::forward<T>(v);
            return &root_;
        }
        if (stack_.size() > max_depth) {
            stop = Stop::too_deep;
            return nullptr;
        }
        Open& parent = stack_.back();
        if (parent.value->is_array()) {
            parent.value->push_back(std::forward<T>(v));
            return &parent.value->back();
        }
        // Keys are unique (key() checked): append without ordered_map's linear search.
        if (!parent.keys.empty()) parent.keys.insert(key_);
        auto& members = parent.value->get_ref<ordered_json::object_t&>();
        members.emplace_back(std::move(key_), std::forward<T>(v));
        return &members.back().second;
    }
    template <class T>
    bool put(T&& v) {
        return insert(std::forward<T>(v)) != nullptr;
    }
    bool open(ordered_json&& container) {
        ordered_json* const value = insert(std::move(container));
        if (value == nullptr) return false;
        stack_.push_back({value, {}});
        return true;
    }
    bool close() {
        stack_.pop_back();
        return true;
    }

    ordered_json& root_;
    std::vector<Open> stack_;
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

/// Where the scanner is in the document: the chain of keys and indices from the root, turned
/// into a path only for a message.
struct PathStep {
    const PathStep* parent;
    const std::string* key;  ///< nullptr for an array element
    std::size_t index;
};

std::string path_of(const PathStep* step) {
    if (step == nullptr) return "";
    const std::string parent = path_of(step->parent);
    return step->key != nullptr ? member_path(parent, *step->key) : element_path(parent, step->index);
}

}  // namespace

/// Walks the text, in step with the DOM nlohmann built from it, recording positions. Where the
/// builder stopped the parser (a duplicate key, a value nested too deep) the DOM ends early and
/// the scanner reports that at its place. Every read is bounds-checked: text and DOM that do not
/// match (which would be a bug) give an "invalid JSON" error, never a read out of bounds.
class PositionScanner {
public:
    PositionScanner(std::string_view text, const std::string& file, JsonDocument& doc, const DomBuilder& builder)
        : text_(text), file_(file), doc_(doc), builder_(builder), tracker_(text), i_(has_bom(text) ? 3 : 0) {}

    /// Scans the whole text, whose value is `root`.
    void scan_document(const ordered_json& root) {
        scan(&root, nullptr, 0);
        skip_space(text_, i_);
        if (i_ != text_.size()) out_of_step();
    }

private:
    char peek() const { return i_ < text_.size() ? text_[i_] : '\0'; }

    [[noreturn]] void out_of_step() { throw Error(located(file_, tracker_.at(i_), "invalid JSON")); }

    /// Scans the value starting at the next token; `value` is its DOM node, nullptr where the
    /// DOM ended early.
    void scan(const ordered_json* value, const PathStep* step, std::size_t depth) {
        skip_space(text_, i_);
        const TextPosition at = tracker_.at(i_);
        if (depth > max_depth)
            throw Error(located(file_, at, "JSON nested deeper than " + std::to_string(max_depth) + " levels"));
        if (value == nullptr) out_of_step();
        // The key, if any, was recorded just before: keep it and add the value.
        auto [it, fresh] = doc_.positions_.try_emplace(value, JsonDocument::Positions{at, at});
        if (!fresh) it->second.value = at;
        const char c = peek();
        if (c == '{' && value->is_object()) {
            ++i_;
            scan_members(*value, step, depth);
        } else if (c == '[' && value->is_array()) {
            ++i_;
            scan_elements(*value, step, depth);
        } else if (c == '"' && value->is_string()) {
            skip_string();
        } else if (c != '\0' && !is_delimiter(c) && !value->is_structured() && !value->is_string()) {
            while (i_ < text_.size() && !is_delimiter(text_[i_])) ++i_;
        } else {
            out_of_step();
        }
    }

    void scan_elements(const ordered_json& array, const PathStep* step, std::size_t depth) {
        for (std::size_t index = 0;; ++index) {
            skip_space(text_, i_);
            if (peek() == ']') {
                ++i_;
                return;
            }
            if (index > 0) expect(',');
            const PathStep element{step, nullptr, index};
            scan(index < array.size() ? &array[index] : nullptr, &element, depth + 1);
        }
    }

    void scan_members(const ordered_json& object, const PathStep* step, std::size_t depth) {
        const auto& members = object.get_ref<const ordered_json::object_t&>();
        for (std::size_t index = 0;; ++index) {
            skip_space(text_, i_);
            if (peek() == '}') {
                ++i_;
                return;
            }
            if (index > 0) expect(',');
            skip_space(text_, i_);
            if (peek() != '"') out_of_step();
            const TextPosition at = tracker_.at(i_);
            skip_string();
            expect(':');
            if (index == members.size()) {
                // The builder stopped the parser at this key, or in its value (too deep).
                if (builder_.stop == Stop::duplicate_key)
                    throw Error(located(file_, at, member_path(path_of(step), builder_.duplicate_key) +
                                                       ": duplicate key " + quote_name(builder_.duplicate_key)));
                scan(nullptr, step, depth + 1);
            }
            const auto& [key, member] = *(members.begin() + static_cast<std::ptrdiff_t>(index));
            doc_.positions_.try_emplace(&member, JsonDocument::Positions{at, at});
            const PathStep child{step, &key, 0};
            scan(&member, &child, depth + 1);
        }
    }

    /// Skips whitespace and the character `c`, which must come next.
    void expect(char c) {
        skip_space(text_, i_);
        if (peek() != c) out_of_step();
        ++i_;
    }

    void skip_string() {
        ++i_;  // opening quote
        while (i_ < text_.size() && text_[i_] != '"') i_ += text_[i_] == '\\' ? 2 : 1;
        if (i_ >= text_.size()) {
            i_ = text_.size();
            out_of_step();
        }
        ++i_;
    }

    std::string_view text_;
    const std::string& file_;
    JsonDocument& doc_;
    const DomBuilder& builder_;
    PositionTracker tracker_;
    std::size_t i_;
};

JsonDocument::JsonDocument(std::string_view text, const std::string& file) {
    // nlohmann's lexer takes a NUL byte for the end of the input, so what follows one would be
    // ignored; JSON text never holds one (inside a string it must be written \u0000).
    if (const std::size_t nul = text.find('\0'); nul != std::string_view::npos)
        throw Error(located(file, position_of_offset(text, nul), "invalid JSON: NUL byte (a scene file is text)"));
    DomBuilder builder(root_);
    const bool ok = ordered_json::sax_parse(text, &builder, ordered_json::input_format_t::json,
                                            /*strict=*/true, /*ignore_comments=*/true);
    if (!ok && builder.stop == Stop::none) {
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
                                "number " + excerpt(text.substr(start, end - start)) +
                                    " is out of range; numbers must be finite as 32-bit floats"));
        }
        // A token of the wrong kind is reported where it starts; a malformed one (invalid
        // string, literal or number) at the character that broke it.
        if (explanation.find(" - unexpected ") != std::string::npos) offset = token_start(text, offset);
        throw Error(located(file, position_of_offset(text, offset), "invalid JSON: " + explanation));
    }
    // About one value per comma, plus the containers: spare the map its rehashing.
    positions_.reserve(static_cast<std::size_t>(std::count(text.begin(), text.end(), ',')) + 16);
    PositionScanner(text, file, *this, builder).scan_document(root_);
    // The scanner reports where the builder stopped the parser; it cannot have run past that.
    if (!ok) throw Error(file + ":1:1: invalid JSON");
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
    if (!is_identifier(key) || key.size() > message_excerpt_characters) return parent + "[" + quote_name(key) + "]";
    return parent.empty() ? std::string(key) : parent + "." + std::string(key);
}

std::string element_path(const std::string& parent, std::size_t index) {
    return parent + "[" + std::to_string(index) + "]";
}

TextPosition position_of_offset(std::string_view text, std::size_t offset) {
    return PositionTracker(text).at(offset);
}

}  // namespace rt
