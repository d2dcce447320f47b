// Tentacle placement by collision-based spiral phyllotaxis (Fowler, Prusinkiewicz & Battjes
// 1992), modified as the paper's section 2.3 describes: bases are added one by one at a fixed
// divergence angle on the oral disc; a base that collides is moved inward, to the next ring,
// until it is tangent to its nearest neighbour.
#pragma once

#include <glm/vec2.hpp>

#include <vector>

namespace blobflow {

/// Settings of the placement, in the oral disc's plane (metres).
struct PhyllotaxisSettings {
    double discRadius = 1.0;   ///< bases stay inside this circle, > 0
    double mouthRadius = 0.0;  ///< and outside this one (the mouth), >= 0
    /// Tentacles per cycle, innermost cycle first: {4, 4, 8, 16} (32, the animation's),
    /// {6, 12, 18, 36} (72) or {6, 10, 16, 32} (64, Stephenson's).
    std::vector<int> pattern{4, 4, 8, 16};
    /// Base radius per cycle, innermost first; one value for all cycles, > 0.
    std::vector<double> baseRadius{0.05};
    double divergenceDegrees = 137.5;  ///< angle between consecutive bases
};

/// One tentacle base.
struct TentacleBase {
    glm::dvec2 position;        ///< in the disc's plane, from its centre
    double radius = 0.0;        ///< base radius, metres
    int cycle = 0;              ///< 0 = innermost
    int order = 0;              ///< 0 = the first base placed (outermost cycle first)
    double angleDegrees = 0.0;  ///< order * divergence, not reduced modulo 360
};

/// Places sum(pattern) bases, outermost cycle first. Base k, at angle k * divergence, starts on
/// its cycle's ring (the rim for the outermost, just inside the previous cycle for the others)
/// and moves inward along its radius while it collides, each move making it tangent to the base
/// it hit. Bases never overlap and stay between the mouth and the rim.
/// @throw ValueError if the pattern or radii are malformed, or if the disc is full before every
/// base is placed (the message says how many fit).
std::vector<TentacleBase> placeTentacles(const PhyllotaxisSettings& settings);

}  // namespace blobflow
