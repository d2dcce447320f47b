// The sea anemone generator (the paper's sections 2.4 and 4.1): a refinement hierarchy of four
// layers built from skeletal primitives.
//
//   level 1  column (cylinder), the global surface; its deformation (elongation scale, swimming
//            bend, placement) carries every level above it rigidly (refinement.h)
//   level 0  pedal disc (torus), a detail anchored at the column's foot
//   level 2  oral disc (torus), a detail anchored at the column's top, the mouth cut from the
//            body by a difference
//   level 3  tentacles (tapered lines bent by Barr's bend), anchored at their bases on the oral
//            disc, placed by collision-based phyllotaxis; controlled blending joins each to the
//            body but never to another tentacle
//
// Local frame: the centre of the pedal disc's underside at the origin, the column along +Y.
#pragma once

#include "core/translucency.h"
#include "nodes/core/material.h"
#include "nodes/core/node.h"
#include "nodes/creatures/phyllotaxis.h"

#include <cstdint>
#include <vector>

namespace blobflow {

/// How the tentacles of one layer (cycle) bend at rest: an angle in [minDegrees, maxDegrees]
/// drawn per tentacle from the seed, toward the mouth (inward), away from it (outward), either of
/// the two, or toward a side drawn per tentacle (random). On top of it, each tentacle's own seeded
/// smooth noise moves its bend angle and turns its bend direction (about its base's axis), at
/// rest and throughout, by at most these amplitudes.
struct TentacleLayer {
    enum class Direction { Inward, Outward, Either, Random };
    Direction direction = Direction::Outward;
    double minDegrees = 0.0;
    double maxDegrees = 90.0;
    double noiseBendDegrees = 0.0;       ///< amplitude of the noise on the bend angle, >= 0
    double noiseDirectionDegrees = 0.0;  ///< amplitude of the noise on the bend direction, >= 0
};

/// The parameters of a species (everything a preset sets). Lengths in metres; the defaults are
/// S. coccinea's (configs/presets/stomphia_coccinea.json).
struct AnemoneSpecies {
    double bodyLength = 0.04;        ///< pedal disc underside to oral disc top
    double bodyRadius = 0.016;       ///< column surface radius
    double pedalDiscRadius = 0.022;  ///< outer radius of the pedal disc (lower disc)
    double oralDiscRadius = 0.022;   ///< outer radius of the oral disc (upper disc)
    double discThickness = 0.007;    ///< both discs' tube diameter
    double mouthRadius = 0.0035;
    /// Pattern, divergence and base radii (the disc and mouth radii are set from the discs).
    PhyllotaxisSettings tentacles{1.0, 0.0, {4, 4, 8, 16}, {0.0014, 0.0017, 0.002, 0.0023}, 137.5};
    double tentacleLength = 0.02;
    double tentacleTipRadius = 0.0011;  ///< surface radius at the tip (base radius: phyllotaxis)
    std::vector<TentacleLayer> layers;  ///< innermost first; the last one serves outer cycles
    uint64_t seed = 1;                  ///< draws each tentacle's place in its layer's range
    double noiseFrequency = 0.3;        ///< Hz: features per second of the tentacles' noise, > 0
    /// Super-elliptic blend exponent (Ricci) joining the column and the discs, >= 1: 1 is the
    /// plain sum; larger values give a tighter fillet where the column meets the discs.
    double bodyBlendExponent = 2.0;
    Material column{{0.78, 0.12, 0.08}, 0.45};
    Material discs{{0.85, 0.35, 0.25}, 0.45};
    Material tentacleMaterial{{0.95, 0.85, 0.8}, 0.35};
    Translucency translucency;  ///< the tissue's, for renderers; opaque by default

    /// The default layers: the paper's four bend ranges (inward 0-120, random orientations 0-90,
    /// outward 60-150, outward 60-270) with noise of the scene's choosing (the paper gives no
    /// amplitudes): 12, 10, 8, 8 degrees on the bend and 15, 40, 15, 15 on its direction.
    static std::vector<TentacleLayer> defaultLayers();
};

/// Where the anemone is and what shape it is in, at one time. Every member is a plain number so
/// that the behaviour can interpolate between poses.
struct AnemonePose {
    /// The scene's placement of the anemone (its path and matrix tracks), applied after the
    /// response's own motion (position, spin, fall): identity keeps it where the response puts it.
    Mat4 placement{1.0};
    Vec3 position{0.0};        ///< where the pedal disc's centre sits, scene metres
    double spinDegrees = 0.0;  ///< about the body's own axis (detachment's whirl)
    double fallDegrees = 0.0;  ///< about the scene's Z axis through the foot (recovery)
    double stretch = 1.0;      ///< column length factor (elongation)
    double radialScale = 1.0;  ///< column radius factor (elongation, solved for volume)
    /// Oral disc diameter factor against rest, whatever the column's radius (elongation: the
    /// disc expands); the tentacles' bases ride its rim.
    double oralDiscScale = 1.0;
    double pedalScale = 1.0;   ///< pedal disc diameter factor (detachment)
    double pedalDome = 0.0;    ///< metres the pedal disc's margin lifts over its convex centre
    double bendDegrees = 0.0;  ///< total bend of the column over its middle (swimming)
    double bendDirectionDegrees = 0.0;  ///< the side it bends toward, about +Y from +X
    double closure = 0.0;               ///< 0 open .. 1 oral disc closed (sphincter)
    double withdrawal = 0.0;      ///< 0 out .. 1 tentacles inside the oral disc (then removed)
    double tentacleLength = 1.0;  ///< factor on the species' tentacle length
    double timeSeconds = 0.0;     ///< scene time: drives each tentacle's noise
    double tentacleNoise = 1.0;   ///< factor on the tentacles' noise amplitudes (0: still)
    /// Tentacles held at their tips (adhesion): per tentacle, a weight in [0, 1] (0 free, 1 the tip
    /// on its target; empty: none held) and the target, scene metres. A held tentacle bends and
    /// stretches along the circular arc from its base that reaches the target.
    std::vector<double> holdWeight;
    std::vector<Vec3> holdTarget;
    /// Each tentacle's layer, continuous: 0 innermost. At rest, its cycle; the initial response
    /// moves every tentacle inward layer by layer. Empty means "at rest".
    std::vector<double> layerOf;
};

/// The posed anemone, with the parts the behaviour and the checks look at.
struct AnemoneModel {
    NodePtr node;                     ///< body and tentacles, controlled blend
    NodePtr body;                     ///< column, discs and mouth, without tentacles
    std::vector<NodePtr> tentacles;   ///< the visible tentacles, in scene space
    std::vector<int> tentacleIndex;   ///< which base each of them grows from
    std::vector<Vec3> tentacleTips;   ///< the tip of each one's skeleton, scene space
    std::vector<Vec3> tentacleBases;  ///< the base of each one's skeleton, scene space
    /// m^3: each one's tapered tube (a frustum of its base and tip radii; bends keep it)
    std::vector<double> tentacleVolumes;
    Vec3 axis{0, 1, 0};  ///< the body's axis: foot to top of the deformed column
    Vec3 top{0.0};       ///< centre of the oral disc, scene space
    /// Where the body's widths are measured (measureBody): each a point on the column's axis and
    /// the normal of the plane across it there, scene space. The oral disc's ring, the pedal
    /// disc's ring, and the column halfway between its ends.
    Vec3 oralCentre{0.0}, oralNormal{0, 1, 0};
    Vec3 pedalCentre{0.0}, pedalNormal{0, 1, 0};
    Vec3 middle{0.0}, middleNormal{0, 1, 0};
    double reach = 0.0;  ///< metres: no part of the body lies farther than this from the axis
};

/// The widths of the posed body's surface (AnemoneModel::body, without the tentacles), measured
/// across its axis: in each plane of the model, rays from the axis point outward; the outermost
/// crossing of the body's surface (field 1/2) along each, refined by bisection.
struct BodyWidths {
    double oralDiscDiameter = 0.0;   ///< metres: mean outer diameter at the oral disc's ring
    double pedalDiscDiameter = 0.0;  ///< metres: mean outer diameter at the pedal disc's ring
    double columnRadius = 0.0;       ///< metres: mean surface radius halfway up the column
};

/// Measures the body of a posed model on `rays` rays per plane (an even number >= 4); a plane
/// where no ray meets the surface reads 0.
BodyWidths measureBody(const AnemoneModel& model, int rays = 16);

/// The outer diameter of `body`'s surface (field 1/2) across `normal` through `centre`: the
/// mean over opposite pairs of `rays` rays (even, >= 4) of the distance between their outermost
/// crossings, searched within `reach` of the centre; 0 when no ray meets the surface.
double surfaceDiameterAcross(const Node& body, const Vec3& centre, const Vec3& normal, double reach,
                             int rays = 16);

/// The generator: the species' tentacle bases (phyllotaxis) and every tentacle's draw from the
/// seed are made once; model() builds the BlobTree of any pose.
class Anemone {
public:
    /// @throw ValueError for sizes that do not fit (tentacles that do not fit the disc, a mouth
    /// wider than the disc, non-positive lengths).
    explicit Anemone(AnemoneSpecies species);

    const AnemoneSpecies& species() const { return mSpecies; }
    const std::vector<TentacleBase>& bases() const { return mBases; }
    /// Signed rest bend (degrees, + outward) of tentacle i if it were in layer `layer`, along
    /// its layer's direction (for random layers, toward the tentacle's drawn side).
    double bendInLayer(size_t tentacle, int layer) const;
    /// Tentacle i's bend in layer `layer` at time t with noise amplitudes scaled by `noise`: a
    /// vector in the tentacle's base frame, degrees (x radially outward, y along the disc's
    /// rim, toward increasing base angle); its length is the bend angle.
    Vec2 bendAt(size_t tentacle, double layer, double timeSeconds, double noise) const;
    /// The rest pose at a position: every tentacle in its own cycle.
    AnemonePose restPose(const Vec3& position) const;
    AnemoneModel model(const AnemonePose& pose) const;

private:
    /// model()'s steps: the column (level 1), placed; the body, the column with its pedal and
    /// oral discs (levels 0 and 2) and the mouth, into `out`; one tentacle (level 3), into
    /// `out`'s lists.
    struct OralDisc {
        Mat4 motion;    ///< how the oral disc moves with the column
        double scale;   ///< how its size does
        double spread;  ///< factor on distances across the disc, in its frame: its own growth
    };
    NodePtr columnLevel(const AnemonePose& pose) const;
    OralDisc bodyLevels(const AnemonePose& pose, const NodePtr& column, AnemoneModel& out) const;
    NodePtr tentacleLevel(size_t i, const AnemonePose& pose, const OralDisc& oral,
                          AnemoneModel& out) const;

    AnemoneSpecies mSpecies;
    std::vector<TentacleBase> mBases;
    std::vector<double> mDraw;     ///< per tentacle, in [0, 1): its place in a layer's range
    std::vector<double> mSide;     ///< per tentacle, +1 or -1: the side for Either layers
    std::vector<double> mAzimuth;  ///< per tentacle, radians: the side for Random layers
};

}  // namespace blobflow
