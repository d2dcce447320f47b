// Typed errors thrown by node and track code. Library code throws, the CLI chooses exit codes.
#pragma once

#include <stdexcept>
#include <string>

namespace blobflow {

/// A value that a node or track cannot accept (a radius <= 0, an empty key list, ...).
class ValueError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

}  // namespace blobflow
