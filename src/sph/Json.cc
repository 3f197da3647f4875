#include "sph/Json.h"

#include "core/Errors.h"

#include <cmath>
#include <cstdlib>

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

class Parser {
public:
    Parser(const std::string& text, const std::string& source) : s(text), src(source) {}

    JsonValue document() {
        skipWs();
        JsonValue v = value(0);
        skipWs();
        if (pos != s.size()) fail("unexpected text after the JSON document");
        return v;
    }

private:
    const std::string& s;
    const std::string& src;
    std::size_t pos = 0;
    int line = 1;
    std::size_t lineStart = 0;

    [[noreturn]] void fail(const std::string& what) const {
        throw InputError(src + ":" + std::to_string(line) + ":" + std::to_string(pos - lineStart + 1) +
                         ": invalid JSON: " + what);
    }
    void skipWs() {
        while (pos < s.size()) {
            const char c = s[pos];
            if (c == '\n') { ++line; lineStart = pos + 1; }
            else if (c != ' ' && c != '\t' && c != '\r') break;
            ++pos;
        }
    }
    bool eat(char c) {
        if (pos < s.size() && s[pos] == c) { ++pos; return true; }
        return false;
    }
    void expectWord(const char* w) {
        for (const char* p = w; *p; ++p)
            if (!eat(*p)) fail(std::string("expected '") + w + "'");
    }

    JsonValue value(int depth) {
        if (depth > 64) fail("nesting too deep");
        if (pos >= s.size()) fail("unexpected end of file");
        JsonValue v;
        v.line = line;
        const char c = s[pos];
        if (c == '{') {
            ++pos;
            v.type = JsonValue::Type::Object;
            skipWs();
            if (eat('}')) return v;
            for (;;) {
                skipWs();
                if (pos >= s.size() || s[pos] != '"') fail("expected a key in double quotes");
                std::string key = str();
                if (v.find(key)) fail("duplicate key '" + key + "'");
                skipWs();
                if (!eat(':')) fail("expected ':' after key '" + key + "'");
                skipWs();
                JsonValue member = value(depth + 1);
                v.object.emplace_back(std::move(key), std::move(member));
                skipWs();
                if (eat(',')) continue;
                if (eat('}')) return v;
                fail("expected ',' or '}' in an object");
            }
        }
        if (c == '[') {
            ++pos;
            v.type = JsonValue::Type::Array;
            skipWs();
            if (eat(']')) return v;
            for (;;) {
                skipWs();
                v.array.push_back(value(depth + 1));
                skipWs();
                if (eat(',')) continue;
                if (eat(']')) return v;
                fail("expected ',' or ']' in an array");
            }
        }
        if (c == '"') {
            v.type = JsonValue::Type::String;
            v.string = str();
            return v;
        }
        if (c == 't') { expectWord("true"); v.type = JsonValue::Type::Bool; v.boolean = true; return v; }
        if (c == 'f') { expectWord("false"); v.type = JsonValue::Type::Bool; return v; }
        if (c == 'n') { expectWord("null"); return v; }
        if (c == '-' || (c >= '0' && c <= '9')) {
            v.type = JsonValue::Type::Number;
            v.number = num();
            return v;
        }
        fail(std::string("unexpected character '") + c + "'");
    }

    double num() {
        const std::size_t start = pos;
        eat('-');
        if (eat('0')) {
        } else if (pos < s.size() && s[pos] >= '1' && s[pos] <= '9') {
            while (pos < s.size() && std::isdigit(static_cast<unsigned char>(s[pos]))) ++pos;
        } else fail("bad number");
        if (eat('.')) {
            if (!(pos < s.size() && std::isdigit(static_cast<unsigned char>(s[pos])))) fail("bad number");
            while (pos < s.size() && std::isdigit(static_cast<unsigned char>(s[pos]))) ++pos;
        }
        if (pos < s.size() && (s[pos] == 'e' || s[pos] == 'E')) {
            ++pos;
            if (!eat('+')) eat('-');
            if (!(pos < s.size() && std::isdigit(static_cast<unsigned char>(s[pos])))) fail("bad number");
            while (pos < s.size() && std::isdigit(static_cast<unsigned char>(s[pos]))) ++pos;
        }
        const std::string t = s.substr(start, pos - start);
        const double d = std::strtod(t.c_str(), nullptr);
        if (!std::isfinite(d)) fail("number out of range: " + t);
        return d;
    }

    std::string str() {
        ++pos;  // opening quote
        std::string out;
        for (;;) {
            if (pos >= s.size()) fail("unterminated string");
            const char c = s[pos++];
            if (c == '"') return out;
            if (static_cast<unsigned char>(c) < 0x20) fail("control character in a string");
            if (c != '\\') { out += c; continue; }
            if (pos >= s.size()) fail("unterminated string");
            const char e = s[pos++];
            switch (e) {
                case '"': out += '"'; break;
                case '\\': out += '\\'; break;
                case '/': out += '/'; break;
                case 'b': out += '\b'; break;
                case 'f': out += '\f'; break;
                case 'n': out += '\n'; break;
                case 'r': out += '\r'; break;
                case 't': out += '\t'; break;
                case 'u': {
                    if (pos + 4 > s.size()) fail("bad \\u escape");
                    unsigned cp = 0;
                    for (int k = 0; k < 4; ++k) {
                        const char h = s[pos++];
                        cp <<= 4;
                        if (h >= '0' && h <= '9') cp |= unsigned(h - '0');
                        else if (h >= 'a' && h <= 'f') cp |= unsigned(h - 'a' + 10);
                        else if (h >= 'A' && h <= 'F') cp |= unsigned(h - 'A' + 10);
                        else fail("bad \\u escape");
                    }
                    // UTF-8 (surrogate pairs are kept as two code units; scene text is ASCII).
                    if (cp < 0x80) out += char(cp);
                    else if (cp < 0x800) { out += char(0xC0 | (cp >> 6)); out += char(0x80 | (cp & 0x3F)); }
                    else {
                        out += char(0xE0 | (cp >> 12));
                        out += char(0x80 | ((cp >> 6) & 0x3F));
                        out += char(0x80 | (cp & 0x3F));
                    }
                    break;
                }
                default: fail(std::string("bad escape '\\") + e + "'");
            }
        }
    }
};

}  // namespace

JsonValue parseJson(const std::string& text, const std::string& source) {
    return Parser(text, source).document();
}

}  // namespace aniso::sph
