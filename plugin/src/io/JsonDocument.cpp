#include "io/JsonDocument.h"

#include "vo2sim/DataFileError.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace vo2sim {
namespace detail {

namespace {

class Parser {
public:
    Parser(const std::string& text, const std::string& file) : m_s(text), m_file(file) {}

    JsonNodePtr parseDocument() {
        skipSpace();
        JsonNodePtr root = parseValue();
        skipSpace();
        if (m_pos != m_s.size()) error("unexpected text after the end of the document");
        return root;
    }

private:
    [[noreturn]] void error(const std::string& what) const {
        throw DataFileError(m_file, "", m_line, "malformed JSON: " + what);
    }
    bool atEnd() const { return m_pos >= m_s.size(); }
    char peek() const { return atEnd() ? '\0' : m_s[m_pos]; }
    char next() {
        if (atEnd()) error("unexpected end of file");
        char c = m_s[m_pos++];
        if (c == '\n') ++m_line;
        return c;
    }
    void expect(char c) {
        if (peek() != c) error(std::string("expected '") + c + "'");
        next();
    }
    void skipSpace() {
        while (!atEnd() && (peek() == ' ' || peek() == '\t' || peek() == '\n' || peek() == '\r'))
            next();
    }
    void expectWord(const char* w) {
        for (const char* p = w; *p; ++p)
            if (next() != *p) error(std::string("invalid literal, expected '") + w + "'");
    }

    JsonNodePtr parseValue() {
        auto node = std::make_shared<JsonNode>();
        node->line = m_line;
        const char c = peek();
        if (c == '{') {
            node->kind = JsonNode::Kind::Object;
            next();
            skipSpace();
            if (peek() == '}') { next(); return node; }
            while (true) {
                skipSpace();
                if (peek() != '"') error("expected a quoted key");
                std::string key = parseString();
                for (const auto& kv : node->object)
                    if (kv.first == key) error("duplicate key \"" + key + "\"");
                skipSpace();
                expect(':');
                skipSpace();
                node->object.emplace_back(key, parseValue());
                skipSpace();
                if (peek() == ',') { next(); continue; }
                expect('}');
                break;
            }
        } else if (c == '[') {
            node->kind = JsonNode::Kind::Array;
            next();
            skipSpace();
            if (peek() == ']') { next(); return node; }
            while (true) {
                skipSpace();
                node->array.push_back(parseValue());
                skipSpace();
                if (peek() == ',') { next(); continue; }
                expect(']');
                break;
            }
        } else if (c == '"') {
            node->kind = JsonNode::Kind::String;
            node->string = parseString();
        } else if (c == 't') {
            expectWord("true");
            node->kind = JsonNode::Kind::Bool;
            node->boolean = true;
        } else if (c == 'f') {
            expectWord("false");
            node->kind = JsonNode::Kind::Bool;
        } else if (c == 'n') {
            expectWord("null");
        } else if (c == '-' || (c >= '0' && c <= '9')) {
            node->kind = JsonNode::Kind::Number;
            node->number = parseNumber();
        } else {
            error(atEnd() ? "unexpected end of file" : std::string("unexpected character '") + c + "'");
        }
        return node;
    }

    std::string parseString() {
        expect('"');
        std::string out;
        while (true) {
            char c = next();
            if (c == '"') break;
            if (c == '\n') error("newline inside a string");
            if (c != '\\') { out += c; continue; }
            char e = next();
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
                    unsigned code = 0;
                    for (int i = 0; i < 4; ++i) {
                        char h = next();
                        code <<= 4;
                        if (h >= '0' && h <= '9') code |= unsigned(h - '0');
                        else if (h >= 'a' && h <= 'f') code |= unsigned(h - 'a' + 10);
                        else if (h >= 'A' && h <= 'F') code |= unsigned(h - 'A' + 10);
                        else error("invalid \\u escape");
                    }
                    // UTF-8 encode (surrogate pairs are kept as two code units; data files
                    // only use them in free text).
                    if (code < 0x80) out += char(code);
                    else if (code < 0x800) {
                        out += char(0xC0 | (code >> 6));
                        out += char(0x80 | (code & 0x3F));
                    } else {
                        out += char(0xE0 | (code >> 12));
                        out += char(0x80 | ((code >> 6) & 0x3F));
                        out += char(0x80 | (code & 0x3F));
                    }
                    break;
                }
                default: error(std::string("invalid escape '\\") + e + "'");
            }
        }
        return out;
    }

    double parseNumber() {
        const std::size_t start = m_pos;
        if (peek() == '-') next();
        if (!(peek() >= '0' && peek() <= '9')) error("invalid number");
        while (peek() >= '0' && peek() <= '9') next();
        if (peek() == '.') {
            next();
            if (!(peek() >= '0' && peek() <= '9')) error("invalid number");
            while (peek() >= '0' && peek() <= '9') next();
        }
        if (peek() == 'e' || peek() == 'E') {
            next();
            if (peek() == '+' || peek() == '-') next();
            if (!(peek() >= '0' && peek() <= '9')) error("invalid number");
            while (peek() >= '0' && peek() <= '9') next();
        }
        const std::string token = m_s.substr(start, m_pos - start);
        errno = 0;
        char* end = nullptr;
        const double v = std::strtod(token.c_str(), &end);
        if (errno == ERANGE || !std::isfinite(v)) error("number out of range: " + token);
        return v;
    }

    const std::string& m_s;
    const std::string& m_file;
    std::size_t m_pos = 0;
    int m_line = 1;
};

const char* kindName(JsonNode::Kind k) {
    switch (k) {
        case JsonNode::Kind::Null: return "null";
        case JsonNode::Kind::Bool: return "a boolean";
        case JsonNode::Kind::Number: return "a number";
        case JsonNode::Kind::String: return "a string";
        case JsonNode::Kind::Array: return "an array";
        case JsonNode::Kind::Object: return "an object";
    }
    return "?";
}

}  // namespace

JsonView::JsonView(JsonNodePtr node, std::string file, std::string path)
    : m_node(std::move(node)), m_file(std::move(file)), m_path(std::move(path)) {}

void JsonView::fail(const std::string& message) const {
    throw DataFileError(m_file, m_path, m_node->line, message);
}

bool JsonView::has(const std::string& key) const {
    if (!isObject()) return false;
    for (const auto& kv : m_node->object)
        if (kv.first == key) return true;
    return false;
}

JsonView JsonView::get(const std::string& key) const {
    if (!isObject()) fail(std::string("expected an object, found ") + kindName(m_node->kind));
    for (const auto& kv : m_node->object)
        if (kv.first == key)
            return JsonView(kv.second, m_file, m_path.empty() ? key : m_path + "." + key);
    fail("missing key \"" + key + "\"");
}

std::vector<std::string> JsonView::getKeys() const {
    if (!isObject()) fail(std::string("expected an object, found ") + kindName(m_node->kind));
    std::vector<std::string> keys;
    for (const auto& kv : m_node->object) keys.push_back(kv.first);
    return keys;
}

std::size_t JsonView::size() const {
    if (!isArray()) fail(std::string("expected an array, found ") + kindName(m_node->kind));
    return m_node->array.size();
}

JsonView JsonView::at(std::size_t i) const {
    if (i >= size()) fail("index " + std::to_string(i) + " out of range");
    return JsonView(m_node->array[i], m_file, m_path + "[" + std::to_string(i) + "]");
}

double JsonView::asNumber() const {
    if (!isNumber()) fail(std::string("expected a number, found ") + kindName(m_node->kind));
    return m_node->number;
}

bool JsonView::asBool() const {
    if (m_node->kind != JsonNode::Kind::Bool) fail(std::string("expected true or false, found ") + kindName(m_node->kind));
    return m_node->boolean;
}

std::string JsonView::asString() const {
    if (!isString()) fail(std::string("expected a string, found ") + kindName(m_node->kind));
    return m_node->string;
}

std::vector<double> JsonView::asNumberArray() const {
    std::vector<double> out;
    for (std::size_t i = 0; i < size(); ++i) out.push_back(at(i).asNumber());
    return out;
}

JsonView JsonView::sourcedValue(const std::string& key) const {
    JsonView entry = get(key);
    if (!entry.isObject())
        entry.fail("expected {\"value\": ..., \"source\": \"...\"}: every number needs its source");
    JsonView source = entry.get("source");
    if (source.asString().empty()) source.fail("empty source");
    return entry.get("value");
}

double JsonView::getSourcedNumber(const std::string& key) const {
    return sourcedValue(key).asNumber();
}
std::string JsonView::getSourcedString(const std::string& key) const {
    return sourcedValue(key).asString();
}
std::vector<double> JsonView::getSourcedNumberArray(const std::string& key) const {
    return sourcedValue(key).asNumberArray();
}

JsonView parseJson(const std::string& text, const std::string& file) {
    Parser parser(text, file);
    return JsonView(parser.parseDocument(), file, "");
}

std::string readTextFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw DataFileError(path, "", 0, "cannot open file for reading");
    std::ostringstream buf;
    buf << in.rdbuf();
    if (in.bad()) throw DataFileError(path, "", 0, "read error");
    return buf.str();
}

void checkFormat(const JsonView& root, const std::string& format, int maxVersion) {
    const std::string found = root.get("format").asString();
    if (found != format)
        root.get("format").fail("expected format \"" + format + "\", found \"" + found + "\"");
    const double v = root.get("format_version").asNumber();
    if (v != std::floor(v) || v < 1 || v > maxVersion)
        root.get("format_version")
            .fail("unsupported format_version " + std::to_string(v) + " (this vo2sim reads 1.." +
                  std::to_string(maxVersion) + ")");
}

}  // namespace detail
}  // namespace vo2sim
