// A node or track refusing a value: the ValueError thrown and its message.
#pragma once

#include "core/value_error.h"

#include <gtest/gtest.h>

#include <string>

namespace blobflow::test {

/// Runs f and expects a ValueError whose message contains `fragment`.
template <class F>
void expectValueError(F f, const std::string& fragment) {
    try {
        f();
        ADD_FAILURE() << "expected a ValueError containing \"" << fragment << "\"";
    } catch (const ValueError& e) {
        EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
}

}  // namespace blobflow::test
