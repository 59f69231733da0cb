// Internal: a small strict JSON reader for vo2sim's data files.
//
// Why our own: the data files are tiny and every error must name the file, the key path and the
// line (DEVELOPERS.md "bad input gets a clear error"); a generic library reports byte offsets and
// would add a dependency beyond Simbody, SUNDIALS and Eigen.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace vo2sim {
namespace detail {

struct JsonNode;
using JsonNodePtr = std::shared_ptr<const JsonNode>;

struct JsonNode {
    enum class Kind { Null, Bool, Number, String, Array, Object };
    Kind kind = Kind::Null;
    bool boolean = false;
    double number = 0;
    std::string string;
    std::vector<JsonNodePtr> array;
    std::vector<std::pair<std::string, JsonNodePtr>> object;  // in file order
    int line = 0;
};

/// A view of one node of a parsed document that remembers where it is (file and key path), so
/// that every accessor can throw a DataFileError that names both.
class JsonView {
public:
    JsonView(JsonNodePtr node, std::string file, std::string path);

    const std::string& getFile() const { return m_file; }
    const std::string& getPath() const { return m_path; }
    int getLine() const { return m_node->line; }

    bool isObject() const { return m_node->kind == JsonNode::Kind::Object; }
    bool isArray() const { return m_node->kind == JsonNode::Kind::Array; }
    bool isNumber() const { return m_node->kind == JsonNode::Kind::Number; }
    bool isString() const { return m_node->kind == JsonNode::Kind::String; }

    bool has(const std::string& key) const;
    JsonView get(const std::string& key) const;  // throws if missing
    std::vector<std::string> getKeys() const;    // object keys in file order
    std::size_t size() const;                    // array length
    JsonView at(std::size_t i) const;

    double asNumber() const;
    std::string asString() const;
    bool asBool() const;
    std::vector<double> asNumberArray() const;

    /// A sourced value: {"value": x, "source": "..."}. Throws unless the source is a non-empty
    /// string, so that no number enters the model without a citation.
    double getSourcedNumber(const std::string& key) const;
    std::string getSourcedString(const std::string& key) const;
    std::vector<double> getSourcedNumberArray(const std::string& key) const;

    /// Throw a DataFileError located at this node.
    [[noreturn]] void fail(const std::string& message) const;

private:
    JsonView sourcedValue(const std::string& key) const;
    JsonNodePtr m_node;
    std::string m_file;
    std::string m_path;
};

/// Parse JSON text; `file` is used in error messages (a path, or "<built-in name>").
JsonView parseJson(const std::string& text, const std::string& file);
/// Read a whole text file; throws DataFileError naming the path if it cannot be read.
std::string readTextFile(const std::string& path);

/// Check the "format" and "format_version" keys of a vo2sim data file.
void checkFormat(const JsonView& root, const std::string& format, int maxVersion);

}  // namespace detail
}  // namespace vo2sim
