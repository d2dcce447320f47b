// The sea star generator (the paper's sections 2.4 and 4.3): arms of tapered lines blended into a
// central disc, each arm bent by Barr's bend, the skin roughened by seeded bump spheres that are
// placed on the straight arm and ride its bend.
//
// Local frame: the centre of the star's underside at the origin, Y up, arm 0 along +X; the other
// arms at their angles about +Y.
#pragma once

#include "nodes/material.h"
#include "nodes/node.h"

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

namespace blobflow {

class Bend;

/// The parameters of a species. Lengths in metres.
struct StarfishSpecies {
    int arms = 5;
    double armLength = 0.1;        ///< centre to arm tip skeleton
    double armBaseRadius = 0.02;   ///< surface radius where the arm leaves the disc
    double armTipRadius = 0.007;   ///< surface radius at the tip
    double discRadius = 0.03;      ///< central disc surface radius
    double thickness = 0.03;       ///< central disc height
    std::vector<double> armAnglesDegrees;  ///< one per arm about +Y; empty: evenly spread
    int bumpsPerArm = 30;          ///< 0: smooth skin
    double bumpRadius = 0.002;
    uint64_t seed = 3;
    Material skin{{0.55, 0.22, 0.3}, 0.6};
};

/// The star's pose at one time.
struct StarfishPose {
    Mat4 placement{1.0};            ///< local frame to scene
    std::vector<double> armBendDegrees;  ///< per arm, + bends the arm upward; missing are 0
};

/// The posed star.
struct StarfishModel {
    NodePtr node;
    /// The field of the star's upper (aboral) side: the star's field where the point lies above
    /// the mid-plane of the arm (or disc) that contributes most there, 0 elsewhere. What the
    /// anemone senses (Imbricatine is on the upper surface).
    std::function<double(const Vec3&)> upperField;
};

class Starfish {
public:
    /// @throw ValueError for sizes that do not fit or a wrong count of arm angles.
    explicit Starfish(StarfishSpecies species);
    const StarfishSpecies& species() const { return mSpecies; }
    double armAngleDegrees(int arm) const;
    /// @param bumps false leaves the skin smooth (cheaper, for contact tests far from the skin's
    /// detail).
    StarfishModel model(const StarfishPose& pose, bool bumps = true) const;
    /// Radius of a ball about the star's centre that holds its whole support in any pose.
    double reach() const;

private:
    StarfishSpecies mSpecies;
};

}  // namespace blobflow
