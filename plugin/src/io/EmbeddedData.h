// Internal: the data files of models/ that the library carries compiled in (generated at build
// time by cmake/EmbedDataFiles.cmake, so the built-in defaults are the files, never retyped).
#pragma once

#include <string>

namespace vo2sim {
namespace detail {

/// Text of a built-in data file, by its path relative to models/ (e.g.
/// "fiber_types/human_vm401.json"). Throws DataFileError if there is no such built-in file.
const std::string& getEmbeddedDataFile(const std::string& relativePath);

/// Name used for a built-in file in error messages: "<built-in models/...>".
std::string embeddedOrigin(const std::string& relativePath);

}  // namespace detail
}  // namespace vo2sim
