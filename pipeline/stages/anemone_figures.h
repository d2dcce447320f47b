// The escape's figures measured on a frame's mesh: the anemone's part of it (the faces of its
// creature group, creature_labels.h) gives its volume, its lowest point, its body axis and the
// width of its crown; the sequence of body axes over the swimming frames gives the flexions.
#pragma once

#include "core/mesh.h"

#include <openvdb/util/NullInterrupter.h>

#include <glm/vec3.hpp>

#include <optional>
#include <string>
#include <vector>

namespace blobflow {

/// The group whose faces are the anemone's (ScenePart::name).
inline constexpr const char* kAnemoneGroup = "anemone";
/// The group whose faces are the star's.
inline constexpr const char* kStarfishGroup = "starfish";

/// What one frame's mesh shows of the anemone.
struct AnemoneFigures {
    /// Its faces form a closed surface (no boundary edge): false where it is joined to the star
    /// and the labels split the joined surface between them.
    bool closed = false;
    double volume = 0.0;     ///< m^3 inside its faces (divergence theorem); meaningful if closed
    double groundGap = 0.0;  ///< m: the lowest y of its vertices (the floor is y = 0)
    /// m: the lowest y of the star's vertices (group kStarfishGroup), where the mesh has them.
    std::optional<double> starGroundGap;
    /// Unit vector from its pedal end (the centroid of the vertices within a fifth of its
    /// length of its lowest along a hint: the creature state's axis, else +Y) to its centre of
    /// volume.
    glm::dvec3 bodyAxis{0.0, 1.0, 0.0};
    double tiltDegrees = 0.0;  ///< the axis's angle from +Y
    /// m: twice the largest distance from the axis (through the pedal end's centroid) of a
    /// vertex of its oral half along it: the tentacles' crown, or the oral disc where they are
    /// withdrawn.
    double crownWidth = 0.0;
};

/// Measures the anemone on a mesh with creature groups; null where the mesh has no face in the
/// group kAnemoneGroup. `axisHint` (a unit vector, may be unset) starts the axis's refinement
/// and orients it (its oral end on the hint's side). `interrupter` (may be null) is polled as
/// analyzeMesh polls it: @throw FrameInterrupted on a stop.
std::optional<AnemoneFigures> measureAnemone(const Mesh& mesh,
                                             const std::optional<glm::dvec3>& axisHint,
                                             openvdb::util::NullInterrupter* interrupter = nullptr);

/// Smallest tilt of the body axis (degrees from +Y) that a flexion reaches.
constexpr double kFlexionTiltDegrees = 10.0;

/// The body axis's tilt over a sequence of frames, one entry per frame: its axis (unset where
/// the frame has no anemone) and whether the frame counts (the swimming phase's frames).
struct TiltSample {
    std::optional<glm::dvec3> axis;
    bool counted = false;
};

/// Flexions counted from the measured body axes, the running count at each frame: over the
/// counted frames, in order, a flexion begins where the tilt from +Y reaches `thresholdDegrees`
/// and the axis leans to the other side of the last flexion's (the tilt's horizontal parts
/// point apart), or the tilt fell below half the threshold since the last one. A column that
/// never bends counts none, however its schedule reads.
std::vector<int> countFlexions(const std::vector<TiltSample>& samples,
                               double thresholdDegrees = kFlexionTiltDegrees);

}  // namespace blobflow
