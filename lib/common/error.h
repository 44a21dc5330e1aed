// exshade/common/error.h — the typed errors the library throws.
// Contract: every message names the file (and the grid, where there is one) and the problem, in
// one line. Tools catch these in main(), print "TOOL: error: MESSAGE" and exit 1 (2 for UsageError).
#pragma once
#include <stdexcept>
#include <string>

namespace exshade {

/// Any failure the library reports: a bad file, a bad grid, a failed computation.
struct Error : std::runtime_error {
    using std::runtime_error::runtime_error;
};
/// A file cannot be read, is truncated or corrupt, or cannot be written.
struct FileError : Error {
    FileError(const std::string& path, const std::string& what) : Error(path + ": " + what) {}
};
/// A value or option is outside what the library accepts (bad usage, exit 2 in the tools).
struct UsageError : Error {
    using Error::Error;
};

} // namespace exshade
