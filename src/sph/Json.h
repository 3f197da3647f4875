// The scene files' JSON (RFC 8259, parsed by nlohmann-json): no comments, no trailing commas,
// no duplicate keys. Syntax errors throw InputError "<file>:<line>:<col>: invalid JSON: <problem>",
// a duplicate key InputError "<file>: invalid JSON: duplicate key '<key>'".
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace aniso::sph {

struct JsonValue {
    enum class Type { Null, Bool, Number, String, Array, Object };
    Type type = Type::Null;
    bool boolean = false;
    double number = 0;
    std::string string;
    std::vector<JsonValue> array;
    std::vector<std::pair<std::string, JsonValue>> object;  ///< in file order

    bool isNumber() const { return type == Type::Number; }
    bool isString() const { return type == Type::String; }
    bool isArray() const { return type == Type::Array; }
    bool isObject() const { return type == Type::Object; }
    /// Member by key, or nullptr.
    const JsonValue* find(const std::string& key) const;
};

const char* jsonTypeName(JsonValue::Type t);

/// Parses a whole document. `source` names the file in error messages.
JsonValue parseJson(const std::string& text, const std::string& source);

}  // namespace aniso::sph
