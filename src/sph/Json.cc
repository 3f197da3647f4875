#include "sph/Json.h"

#include "core/Errors.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <set>

namespace aniso::sph {

const JsonValue* JsonValue::find(const std::string& key) const {
    for (const auto& kv : object)
        if (kv.first == key) return &kv.second;
    return nullptr;
}

const char* jsonTypeName(JsonValue::Type t) {
    switch (t) {
        case JsonValue::Type::Null: return "null";
        case JsonValue::Type::Bool: return "a boolean";
        case JsonValue::Type::Number: return "a number";
        case JsonValue::Type::String: return "a string";
        case JsonValue::Type::Array: return "an array";
        case JsonValue::Type::Object: return "an object";
    }
    return "?";
}

namespace {

using Json = nlohmann::ordered_json;  // members in file order

constexpr int kMaxDepth = 64;

/// "<source>:<line>:<column>: invalid JSON: <what>" for the byte at `offset` (0-based) of `text`.
[[noreturn]] void failAt(const std::string& text, std::size_t offset, const std::string& source,
                         const std::string& what) {
    offset = std::min(offset, text.size());
    const std::size_t lineStart = text.rfind('\n', offset == 0 ? 0 : offset - 1);
    const long line = 1 + long(std::count(text.begin(), text.begin() + long(offset), '\n'));
    const std::size_t column = offset - (lineStart == std::string::npos || offset == 0 ? 0 : lineStart + 1) + 1;
    throw InputError(source + ":" + std::to_string(line) + ":" + std::to_string(column) + ": invalid JSON: " + what);
}

JsonValue converted(const Json& j) {
    JsonValue v;
    switch (j.type()) {
        case Json::value_t::null: v.type = JsonValue::Type::Null; break;
        case Json::value_t::boolean: v.type = JsonValue::Type::Bool, v.boolean = j.get<bool>(); break;
        case Json::value_t::number_integer:
        case Json::value_t::number_unsigned:
        case Json::value_t::number_float: v.type = JsonValue::Type::Number, v.number = j.get<double>(); break;
        case Json::value_t::string: v.type = JsonValue::Type::String, v.string = j.get<std::string>(); break;
        case Json::value_t::array:
            v.type = JsonValue::Type::Array;
            for (const Json& e : j) v.array.push_back(converted(e));
            break;
        case Json::value_t::object:
            v.type = JsonValue::Type::Object;
            for (const auto& [key, e] : j.items()) v.object.emplace_back(key, converted(e));
            break;
        default: break;  // binary and discarded values do not come out of the text parser
    }
    return v;
}

}  // namespace

JsonValue parseJson(const std::string& text, const std::string& source) {
    // nlohmann-json's strict parser (no comments, no trailing commas); the callback refuses
    // duplicate keys (which nlohmann would keep the last of) and nesting deeper than 64.
    std::vector<std::set<std::string>> keys;
    const auto callback = [&](int depth, Json::parse_event_t event, Json& parsed) {
        if (depth > kMaxDepth) throw InputError(source + ": invalid JSON: nesting too deep");
        if (event == Json::parse_event_t::object_start) keys.emplace_back();
        else if (event == Json::parse_event_t::object_end) keys.pop_back();
        else if (event == Json::parse_event_t::key && !keys.back().insert(parsed.get<std::string>()).second)
            throw InputError(source + ": invalid JSON: duplicate key '" + parsed.get<std::string>() + "'");
        return true;
    };
    try {
        return converted(Json::parse(text, callback, /*allow_exceptions=*/true, /*ignore_comments=*/false));
    } catch (const Json::parse_error& e) {
        // e.byte: 1-based index of the byte where the parser stopped; what(): "[json.exception...]
        // parse error at line L, column C: <problem>" (the position is ours, from e.byte).
        std::string what = e.what();
        const std::size_t column = what.find("column ");
        const std::size_t colon = column == std::string::npos ? std::string::npos : what.find(": ", column);
        if (colon != std::string::npos) what = what.substr(colon + 2);
        if (what.find("expected end of input") != std::string::npos)
            what = "unexpected text after the JSON document (" + what + ")";
        failAt(text, e.byte == 0 ? 0 : e.byte - 1, source, what);
    }
}

}  // namespace aniso::sph
