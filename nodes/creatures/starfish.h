// The sea star generator (the paper's sections 2.4 and 4.3): arms of tapered lines blended into a
// central disc, each arm bent by Barr's bend; the skin a seeded procedural mottling in the colour
// (the animation's texture), optionally roughened by seeded bump spheres that are placed on the
// straight arm and ride its bend.
//
// Local frame: the disc's and arms' skeletons half the thickness above the origin (their blended
// surface reaches below it: 14.5 mm for the default species), Y up, arm 0 along +X; the other
// arms at their angles about +Y.
#pragma once

#include "core/translucency.h"
#include "nodes/core/material.h"
#include "nodes/core/node.h"

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

namespace blobflow {

class Bend;

/// The parameters of a species. Lengths in metres.
struct StarfishSpecies {
    int arms = 5;
    double armLength = 0.1;                ///< centre to arm tip skeleton
    double armBaseRadius = 0.02;           ///< surface radius where the arm leaves the disc
    double armTipRadius = 0.007;           ///< surface radius at the tip
    double discRadius = 0.03;              ///< central disc surface radius
    double thickness = 0.03;               ///< central disc height
    std::vector<double> armAnglesDegrees;  ///< one per arm about +Y; empty: evenly spread
    int bumpsPerArm = 0;                   ///< bump spheres (optional); 0: smooth skin
    double bumpRadius = 0.002;
    uint64_t seed = 3;
    Material skin{{0.55, 0.22, 0.3}, 0.6};
    Translucency translucency;  ///< the skin's, for renderers; opaque by default
    /// The skin's texture (the paper's animation replaced the bumps by one): seeded procedural
    /// mottling of `mottleColor` over `skin`, in the star's own frame, so that it rides the star.
    bool mottled = true;
    Vec3 mottleColor{0.85, 0.38, 0.2};
    double mottleSize = 0.012;     ///< metres: the size of a blotch, > 0
    double mottleCoverage = 0.35;  ///< share of the skin the blotches cover, in [0, 1]
    uint64_t mottleSeed = 5;
};

/// The skin's colour at a point of the star's local frame: `skin` where the seeded noise field is
/// below its coverage threshold, `mottleColor` above it, with a soft edge between. Pure function
/// of (species, point).
Material starfishSkinAt(const StarfishSpecies& species, const Vec3& local);

/// The star's pose at one time.
struct StarfishPose {
    Mat4 placement{1.0};                 ///< local frame to scene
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

/// A point carried by the star: the arm it is on (-1: the central disc) and where it is in that
/// arm's own frame before the arm's bend. It moves with the star and with its arm's bend.
struct StarAnchor {
    int arm = -1;
    Vec3 local{0.0};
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
    /// The anchor of a scene point on the star in this pose: the arm nearest in angle (the disc
    /// within 0.8 of its radius), its bend undone. pointOf(pose, anchorOf(pose, p)) == p.
    StarAnchor anchorOf(const StarfishPose& pose, const Vec3& scenePoint) const;
    /// Where an anchor is, in the scene, with the star in this pose.
    Vec3 pointOf(const StarfishPose& pose, const StarAnchor& anchor) const;

private:
    StarfishSpecies mSpecies;
};

}  // namespace blobflow
