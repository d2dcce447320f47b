// Errors of reading and writing files. Library code throws, the CLI chooses exit codes.
#pragma once

#include <stdexcept>
#include <string>

namespace blobflow {

/// A file could not be read or written (missing, unwritable, full disk, corrupt content).
class IoError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// A file that was read but does not hold what blobflow writes (damaged, truncated, edited by
/// hand, NaN coordinates): bad input, exit 2, where IoError's other cases (cannot open, cannot
/// write, disk full) are I/O failures, exit 3. The message names the file.
class CacheFileError : public IoError {
public:
    using IoError::IoError;
};

/// Data from a user's files that a stage or exporter cannot use (a mesh OpenSubdiv refuses):
/// bad input, exit 2. The message names the file where the thrower knows it.
class DataError : public std::invalid_argument {
public:
    using std::invalid_argument::invalid_argument;
};

}  // namespace blobflow
