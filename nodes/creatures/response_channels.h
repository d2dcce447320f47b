// The escape response's pose channels: each scalar of the anemone's pose that the response moves
// is one track over time (channelTrack in escape_response.h). A channel's track gives the phases'
// values unless the scene keys the channel (ResponseSettings::tracks), whose track replaces them.
#pragma once

#include "nodes/creatures/anemone.h"

#include <cstddef>

namespace blobflow {

enum class ResponseChannel {
    Closure,
    Withdrawal,
    Stretch,
    RadialScale,
    OralDiscScale,
    TentacleLength,
    PedalScale,
    PedalDome,
    OffsetX,  ///< metres the pedal disc's centre is moved from the anemone's position
    OffsetY,
    OffsetZ,
    SpinDegrees,
    BendDegrees,
    BendDirectionDegrees,
    FallDegrees,
    TentacleNoise,
};

/// How many channels there are.
inline constexpr size_t kResponseChannels = size_t(ResponseChannel::TentacleNoise) + 1;

/// The channel's value in `pose`; the offsets are measured from `origin`.
double channelValue(const AnemonePose& pose, ResponseChannel channel, const Vec3& origin);

/// Sets the channel in `pose` to `value` (an offset from `origin` for the offsets).
void setChannel(AnemonePose& pose, ResponseChannel channel, double value, const Vec3& origin);

}  // namespace blobflow
