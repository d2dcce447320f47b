// The creatures of a scene over time: the anemone and the sea star with their placement tracks,
// the anemone's escape response, the tentacles the star holds, the sea floor, and what each
// frame poses and measures of them (pipeline/config/creature_reader.h reads them from a scene).
#pragma once

#include "core/creature_state.h"
#include "nodes/core/material.h"
#include "nodes/creatures/escape_response.h"
#include "nodes/creatures/starfish.h"
#include "nodes/tracks/track.h"

#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace blobflow {

/// Seconds of the backward difference that measures the tentacle tips' speed.
constexpr double kTipSpeedStep = 0.01;

/// A tentacle held by the star (the paper's section 3: "the tentacles then adhere to the
/// starfish on contact"): from the time it touched, its tip rests on the point of the star's
/// surface where it touched, carried by the star and its arm's bend, until the initial response
/// pulls it in (pulledIn): the hold weakens as the tentacle moves one layer inward or withdraws,
/// and is gone when it has.
struct Adhesion {
    int tentacle = 0;       ///< index of the tentacle's base
    double from = 0.0;      ///< seconds: when it touched
    double until = 0.0;     ///< seconds: the initial response's start, when the pull begins
    double released = 0.0;  ///< seconds: the first time after `until` it is pulled in fully
    /// Where its tip's skeleton is held: a tip radius out from the star's surface, along its
    /// normal, so that the tip's surface rests on the star's.
    StarAnchor anchor;
};

/// How far the response has pulled tentacle i in, in [0, 1]: the layers it has moved inward
/// from its own cycle, or its withdrawal, whichever is more (0 at rest).
double pulledIn(const Anemone& anemone, const AnemonePose& pose, size_t i);

/// The sea floor: a horizontal plane the creatures rest on, exported as a rectangle of its own.
struct SeaFloor {
    double height = 0.0;  ///< scene metres (y)
    /// The exported square's side, metres, centred below the anemone; unset: the rectangle the
    /// creatures cover over the shot (CreatureScene::floorExtent).
    std::optional<double> size;
    Material material{{0.42, 0.38, 0.3}, 0.9};
};

/// Metres the floor reaches beyond the ground the creatures cover, where its size is not set.
constexpr double kFloorMargin = 0.05;

/// Metres to which the anemone's lowest point is found when it is set on the floor: half a voxel
/// of the default scene's final quality (0.8 mm).
constexpr double kFloorTolerance = 4e-4;

/// The lowest solid point of the star's posed surface (lowestSolidPoint to kFloorTolerance),
/// remembered by pose: a frame asks for the star at one time several times (its pose, its
/// state, the holds, the shot's bounds), and each search takes milliseconds. Safe to share
/// between threads; a copy starts empty.
class StarLowestPoints {
public:
    StarLowestPoints() = default;
    StarLowestPoints(const StarLowestPoints&) {}
    StarLowestPoints& operator=(const StarLowestPoints&) {
        clear();
        return *this;
    }
    double at(const Starfish& starfish, const StarfishPose& pose) const;
    void clear() const;

private:
    static constexpr size_t kMaxPoses = 8192;  ///< forgets them all past this many
    mutable std::mutex mMutex;
    mutable std::map<std::vector<double>, double> mLowest;  ///< placement, then the arm bends
};

class CreatureScene {
public:
    std::optional<Anemone> anemone;
    std::string anemoneSpecies;  ///< the preset's "species", for people
    Vec3 anemonePosition{0.0};
    /// The anemone's placement (the paper's section 4.3: moved by path, rotation, scale and
    /// translation tracks): translate(path(t)) * matrix(t), either optional, composed with the
    /// response's own motion (applied after it).
    Vec3Track anemonePath;
    MatrixTrack anemoneMatrix;
    Mat4 anemonePlacement(double t) const;
    std::optional<Starfish> starfish;
    std::string starfishSpecies;
    /// Where the star is: its centre across the floor (x, z) and the height of its lowest
    /// posed point above the floor (y; 0: it crawls on the floor; starfishPose).
    Vec3Track starfishPath;
    MatrixTrack starfishOrientation;    ///< follows the path (arm 0 leading)
    std::vector<ScalarTrack> armBends;  ///< per arm, degrees (noise, plus the reaching arm's track)
    std::unique_ptr<EscapeResponse> response;
    /// Both fields reach this value at a common point: the surfaces touch (0.5: they overlap).
    double contactThreshold = 0.5;
    double contactSteps = 0.0;        ///< steps of the contact search at load (the load limits)
    double contactWork = 0.0;         ///< its work, as ContactWork::work
    std::vector<Adhesion> adhesions;  ///< found once, after the response is simulated
    /// The sea floor (the substratum), the scene's "floor": once the anemone has let go of it,
    /// no part of the anemone goes below it, and after the fall it lies on it (floorOffset).
    SeaFloor floor;
    /// contentHash of the "anemone", "starfish" and "floor" sections as read, each laid over
    /// its preset, without the fields that animate the creatures (their paths, matrix, heading,
    /// arm bends and reach: poseKey holds what they give a frame): what the creatures are made
    /// of (Scene::structureHash).
    std::string sectionsHash;
    /// The seat's searches, by pose (starfishPose).
    StarLowestPoints starLowestPoints;

    /// The star at t: placed on its path, turned to follow it, its arms bent by their tracks,
    /// and seated by its posed surface's lowest point (lowestSolidPoint), which lies the path's
    /// height above the floor.
    StarfishPose starfishPose(double t) const;
    /// The star at t as starfishPose places it, before it is seated: only its height differs.
    StarfishPose unseatedStarfishPose(double t) const;
    /// The floor's extent (lo.y = hi.y = its height): the square of `floor.size` centred below
    /// the anemone's position where set; otherwise the ground under both creatures over [t0, t1]
    /// seconds (the x-z bounds of each one's posed surface's support, every tenth of a second and
    /// at t1), kFloorMargin wider on every side.
    Box3 floorExtent(double t0, double t1) const;
    /// The response's pose at t, placed by the scene's tracks, with its held tentacles, and on
    /// the floor (floorOffset).
    AnemonePose anemonePose(double t) const;
    /// anemonePose before floorOffset moves it: the response's pose, placed by the scene's
    /// tracks, with its held tentacles.
    AnemonePose heldAnemonePose(double t) const;
    /// How far floorOffset brings the anemone down onto the floor at t, in [0, 1] (over the
    /// recovery's fall), or nullopt where it stands on its pedal disc (no offset).
    std::optional<double> floorSettle(double t) const;
    /// Metres the posed anemone at t is raised (+) or lowered (-) onto the floor, by its posed
    /// surface's lowest point (lowestSolidPoint): from the detachment on, raised wherever it
    /// would go below the floor; over the recovery's fall, brought down until that point lies on
    /// the floor, where it stays while inert, re-attaching and righting itself.
    double floorOffset(double t, const AnemonePose& pose) const;
    /// The creatures at time t: body, tentacles (their union) and star under one controlled
    /// blend over the path body - tentacles - star: each tentacle blends with the body and with
    /// the star, and nothing else blends.
    NodePtr pose(double t) const;
    /// The creatures unposed, as pose(t) composes them: the anemone in its rest pose (every
    /// tentacle in its own layer, without noise, the pedal disc's centre at the origin, its
    /// tentacles withdrawn where they are at t) and the star with straight arms in its own
    /// frame. What rest positions are measured in (pipeline/stages/motion.h).
    NodePtr restPose(double t) const;
    /// Every number the creatures at t are made of, as text, each exactly: the anemone's
    /// heldAnemonePose and floorSettle (at t and at state's earlier time for the tips' speed),
    /// the star's unseatedStarfishPose, the response's phase and activity. With the creatures'
    /// shapes and materials (sectionsHash), they decide pose(t), restPose(t) and state(t), the
    /// seat and the floor's offset following from them: what a frame's key holds of the
    /// creatures (pipeline/run/resume.h), so that an edit of their animation keeps the frames
    /// it leaves as they were.
    std::string poseKey(double t) const;
    /// What the checks report of the creatures at time t (frame left at its default), measured
    /// on the posed surfaces: the phase, the tentacles (visible: a tip outside the body;
    /// adhered: its surface within `contactDistance` metres of the star's, adheredTentacles;
    /// the mean speed of the visible tips), the widths of the discs and the column
    /// (measureBody), the body's axis and the anemone's activity.
    CreatureState state(double t, double contactDistance) const;
    /// Does the star's upper surface touch a tentacle of the anemone in this pose at t?
    bool touching(double t, const AnemonePose& pose) const;
    /// Which of the posed tentacles (indices into AnemoneModel::tentacles) the star's upper
    /// surface touches at t.
    /// The first point found where each touches it goes into `points` (when given).
    std::vector<size_t> touchedTentacles(double t, const AnemoneModel& anemone, size_t samples = 16,
                                         std::vector<Vec3>* points = nullptr) const;
    /// Makes the anemone's response and simulates it over [t0, t1] seconds, testing for contact
    /// every `step` (touching), then finds the tentacles the star holds (findAdhesions).
    /// @throw ValueError for settings the response refuses.
    void respond(const ResponseSettings& settings, double t0, double t1, double step);
    /// Steps each episode from its contact to its initial response by `step` seconds; every
    /// tentacle that touches the star's upper surface meanwhile adheres there (adhesions), held
    /// at the point of the star's surface nearest the touch.
    void findAdhesions(double step);
};

/// Which of the posed tentacles (indices into AnemoneModel::tentacles) have a surface within
/// `distance` metres (> 0) of the star's surface (field 1/2 of both): a point inside the
/// tentacle that is inside the star too, or from which `distance` up the star's field's
/// gradient is inside the star (the surface lies between). The overlap of the tentacle's bounds
/// with the star's, `distance` wider, is split while both fields' intervals allow a touch, down
/// to cells of `distance` / 4, each tested at its centre, `distance` and the cell's half
/// diagonal from the star (the centre may lie that far inside the tentacle's surface).
std::vector<size_t> adheredTentacles(const AnemoneModel& anemone, const Node& star,
                                     double distance);

/// The height of the lowest point of `node`'s solid (field 1/2 or more), to `tolerance` metres
/// (> 0): cells of its bounds, lowest first, split while the field's interval allows a solid
/// point, down to cells of `tolerance`; the first whose centre is solid gives its centre's
/// height. +infinity when nothing is solid; `below` when nothing solid lies below it.
double lowestSolidPoint(const Node& node, double tolerance,
                        double below = std::numeric_limits<double>::infinity());

/// The lowest solid point of the posed anemone's foot: of its body (lowestSolidPoint) where a
/// point lies at most `depth` metres above the pedal disc's ring, along the pedal normal.
double lowestFootPoint(const AnemoneModel& anemone, double depth, double tolerance);

/// The lowest solid point of the posed anemone (lowestSolidPoint), its body's and each
/// tentacle's (their blend adds only where they meet, above the lowest of them).
double lowestAnemonePoint(const AnemoneModel& anemone, double tolerance);

}  // namespace blobflow
