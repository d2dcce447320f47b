// The escape response of the anemone to the sea star (the paper's sections 3 and 4.2): contact
// with the star's upper surface, a latency, then the phases in a configurable sequence, each with
// a duration and an intensity. A state machine over time turns contacts into episodes; each
// episode's phases turn the anemone's pose, step by step, from where the last episode left it.
#pragma once

#include "nodes/creatures/anemone.h"
#include "nodes/creatures/response_channels.h"
#include "nodes/tracks/track.h"

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace blobflow {

enum class Phase { Rest, Latency, InitialResponse, Elongation, Detachment, Swimming, Recovery };

/// "rest", "latency", "initial_response", "elongation", "detachment", "swimming", "recovery".
const char* phaseName(Phase phase);

/// Whether the anemone holds the ground: attached (pedal disc on the substratum), swimming
/// (detached: from the jerk, through the whirl and the flexions, to the fall) or inert (lying on
/// its side after swimming, before it re-attaches).
enum class Activity { Attached, Swimming, Inert };

/// "attached", "swimming", "inert".
const char* activityName(Activity activity);

/// One phase of the sequence. Amplitudes are multiplied by the intensity.
struct PhaseSettings {
    Phase phase = Phase::InitialResponse;
    double duration = 1.0;   ///< seconds, > 0
    double intensity = 1.0;  ///< > 0
    // initial response: layer after layer moves inward, then the disc closes over the tentacles
    // elongation
    double volumeGain = 1.0 / 6.0;  ///< body volume gained (water taken in), fraction of rest
    double stretch = 1.6;           ///< column length factor at the end
    double tentacleGrowth = 1.3;    ///< tentacle length factor at the end (longer than before)
    double discGrowth = 1.2;        ///< oral disc diameter factor at the end (it expands), > 0
    // detachment
    double pedalShrink = 0.6;   ///< pedal disc diameter factor
    double domeHeight = 0.004;  ///< metres the pedal disc's margin lifts over its convex centre
    double jerkHeight = 0.03;   ///< metres the anemone jerks upward
    double spins = 3.0;         ///< turns about its axis
    // swimming (Robson 1961): a whirl about the column's axis, then the flexions
    double whirlTurns = 1.0;    ///< turns of the whirl about the column's axis
    double whirlSeconds = 1.0;  ///< the whirl's length, from the phase's start; < duration
    /// Flexions of the column after the whirl, abrupt bending movements: each a sharp
    /// contraction that bends the column to one side and pushes the body, a slower relaxation
    /// upright and a pause while the body sinks; the next bends to the other side. They fill the
    /// rest of the phase, each interval, bend and bending plane drawn from the anemone's seed.
    int flexions = 8;
    /// Share of a flexion's interval spent contracting, (0, 1); the relaxation takes 0.7 of the
    /// rest and the pause the remainder (below 0.41 the contraction is the shorter).
    double fastFraction = 0.3;
    double bendDegrees = 60.0;   ///< total bend of a flexion at full vigour, before its variation
    double variation = 0.3;      ///< relative spread of each interval and bend, [0, 0.9]
    double planeDegrees = 30.0;  ///< spread of each bending plane about the first side, [0, 80]
    double sinkHeight = 0.005;   ///< metres a push lifts the body that it sinks back, >= 0
    /// Vigour grows with elongation: a flexion bends bendDegrees times
    /// (stretch - 1) / (vigourStretch - 1) of the column's stretch when swimming starts (at most
    /// 1.5 times); 1 when vigourStretch <= 1.
    double vigourStretch = 1.6;
    Vec3 drift{0.05, 0.0, 0.0};  ///< metres travelled while swimming, a share at each push
    // recovery
    double fallDegrees = 90.0;  ///< about a horizontal axis, onto its side
    double fallSeconds = 1.0;   ///< the fall's length
    /// How long it lies inert on its side after the fall (Robson: relatively unresponsive),
    /// letting the water out: the column shortens, the disc and tentacles return to normal; then
    /// it re-attaches and rights itself over the rest of the phase. fallSeconds + inertSeconds <
    /// duration.
    double inertSeconds = 3.0;
};

struct ResponseSettings {
    double latency = 5.0;  ///< seconds from first contact to the response (observed: >= 5 s)
    std::vector<PhaseSettings> phases;
    /// The channels the scene keys, by ResponseChannel (null: the phases' values). A keyed
    /// channel's track replaces the phases' value of that channel at every time; the phases still
    /// make every other channel from their own values.
    std::array<ScalarTrack, kResponseChannels> tracks;
    /// The default sequence: the paper's five phases in its order, with durations of the scene's
    /// choosing (the paper gives none): 4, 4, 2.5, 8 and 8 s.
    static std::vector<PhaseSettings> defaultPhases();
};

/// One response: the contact that started it and when each phase begins.
struct Episode {
    double contact = 0.0;
    double start = 0.0;               ///< contact + latency
    std::vector<double> phaseStarts;  ///< one per phase of the sequence
    double end = 0.0;                 ///< recovered: responsive again
    AnemonePose from;                 ///< the pose the episode starts from
};

/// One flexion of a swimming phase: times in seconds from the phase's start.
struct Flexion {
    double start = 0.0;
    double rise = 0.0;     ///< the contraction: the column bends, the body is pushed
    double relax = 0.0;    ///< the return upright
    double pause = 0.0;    ///< upright, sinking
    double bend = 0.0;     ///< degrees at full vigour and intensity, signed by its side
    double azimuth = 0.0;  ///< degrees: its bending plane, about the column's axis
};

/// Is the star's upper surface touching the tentacles, for the anemone in this pose at time t?
using ContactTest = std::function<bool(double t, const AnemonePose& pose)>;

class EscapeResponse {
public:
    /// Solves the column radius each elongation and detachment ends at for the anemone's volume:
    /// its rest volume plus the water its elongations took in; and the one each recovery lies
    /// inert at for its rest volume; and the turn each recovery's foot takes onto the floor.
    /// @throw ValueError for a duration or intensity <= 0, a swimming phase whose whirl does
    /// not end before it does, or a recovery whose fall and inert time fill its duration.
    EscapeResponse(const Anemone& anemone, ResponseSettings settings, const Vec3& restPosition);

    /// Steps from t0 to t1 (seconds) by `step`, testing for contact whenever the anemone is
    /// responsive (at rest, not in latency nor in a response nor recovering).
    void simulate(const ContactTest& contact, double t0, double t1, double step);

    const std::vector<Episode>& episodes() const { return mEpisodes; }
    /// Contacts found while the anemone could not respond (first time of each run of them).
    const std::vector<double>& ignoredContacts() const { return mIgnored; }
    const ResponseSettings& settings() const { return mSettings; }

    Phase phaseAt(double t) const;
    /// The pose at t: the phases', with each keyed channel's value from its track (settings'
    /// tracks); its timeSeconds is t (the tentacles' noise).
    AnemonePose poseAt(double t) const;
    /// The pose the phases make at t, keyed channels aside (each episode starts from it).
    AnemonePose phasePose(double t) const;
    /// Where the anemone stands at rest: what the offset channels are measured from.
    const Vec3& restPosition() const { return mRest; }
    Activity activityAt(double t) const;
    /// The radial scale phase i ends at (solved for elongations and detachments), or a recovery
    /// lies inert at (solved for the rest volume); else the one it starts from.
    double solvedRadialScale(size_t phase) const { return mRadial[phase]; }
    /// Degrees recovery phase i turns the anemone toward upright while it re-attaches, lying on
    /// its side: the smallest turn (solved) that makes its pedal disc's margin its lowest point,
    /// so that the foot is on the floor before it stands up (0 for other phases).
    double footTilt(size_t phase) const { return mFootTilt[phase]; }
    /// The flexions of phase i (swimming phases only; empty for others).
    const std::vector<Flexion>& flexions(size_t phase) const { return mFlexions[phase]; }

private:
    /// The pose after phase i has run for the fraction u of its duration, from `start`.
    AnemonePose applyPhase(size_t i, const AnemonePose& start, double u) const;
    /// The episode and phase index running at t (false if none), and the fraction u of it.
    bool phaseRunning(double t, const Episode*& e, size_t& phase, double& u) const;
    AnemonePose episodePose(const Episode& e, double t) const;
    /// Solves footTilt(i) for a recovery starting from `start`.
    double solveFootTilt(size_t i, const AnemonePose& start);

    const Anemone& mAnemone;
    ResponseSettings mSettings;
    Vec3 mRest;
    std::vector<double> mRadial;
    std::vector<double> mFootTilt;
    std::vector<std::vector<Flexion>> mFlexions;
    std::vector<Episode> mEpisodes;
    std::vector<double> mIgnored;
};

/// The channel's track over time: the scene's keyed track, or the phases' values of the response
/// (which the track holds).
ScalarTrack channelTrack(std::shared_ptr<const EscapeResponse> response, ResponseChannel channel);

/// Volume (m^3) inside the posed anemone, tentacles included: its body's by sampling the body's
/// field on a grid of `cells` along the longest side of its bounds and integrating the inside
/// length of each column with linear interpolation of the crossings, plus each visible
/// tentacle's tube (too thin for that grid; their joins to the disc aside).
double anemoneVolume(const Anemone& anemone, const AnemonePose& pose, int cells = 48);

}  // namespace blobflow
