// When the phases of a creature scene's first escape episode run.
#pragma once

#include "nodes/creatures/creature_scene.h"
#include "nodes/creatures/escape_response.h"

#include <gtest/gtest.h>

#include <utility>

namespace blobflow::test {

/// The start time (s) of the first phase named `phase` in the scene's first episode, and its
/// duration; a test failure and {0, 0} when the sequence has none.
inline std::pair<double, double> phaseTime(const CreatureScene& c, Phase phase) {
    const Episode& e = c.response->episodes().at(0);
    for (size_t i = 0; i < c.response->settings().phases.size(); ++i)
        if (c.response->settings().phases[i].phase == phase)
            return {e.phaseStarts[i], c.response->settings().phases[i].duration};
    ADD_FAILURE() << "no phase " << phaseName(phase);
    return {0.0, 0.0};
}

}  // namespace blobflow::test
