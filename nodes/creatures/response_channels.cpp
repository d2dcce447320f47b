#include "nodes/creatures/response_channels.h"

#include "nodes/creatures/escape_response.h"

#include <iterator>

namespace blobflow {

namespace {

/// The pose's member of each channel, in the order of ResponseChannel; null for the offsets,
/// which are the position's components.
constexpr double AnemonePose::*kMembers[] = {&AnemonePose::closure,
                                             &AnemonePose::withdrawal,
                                             &AnemonePose::stretch,
                                             &AnemonePose::radialScale,
                                             &AnemonePose::oralDiscScale,
                                             &AnemonePose::tentacleLength,
                                             &AnemonePose::pedalScale,
                                             &AnemonePose::pedalDome,
                                             nullptr,
                                             nullptr,
                                             nullptr,
                                             &AnemonePose::spinDegrees,
                                             &AnemonePose::bendDegrees,
                                             &AnemonePose::bendDirectionDegrees,
                                             &AnemonePose::fallDegrees,
                                             &AnemonePose::tentacleNoise};
static_assert(std::size(kMembers) == kResponseChannels);

/// The position's component of an offset channel: 0, 1, 2 for OffsetX, OffsetY, OffsetZ.
int offsetComponent(ResponseChannel channel) {
    return int(channel) - int(ResponseChannel::OffsetX);
}

/// The pose's member that holds the channel (the position's component for an offset).
template <typename Pose>
auto& member(Pose& pose, ResponseChannel channel) {
    if (const auto m = kMembers[size_t(channel)]) return pose.*m;
    return pose.position[offsetComponent(channel)];
}

/// What the channel is measured from: the origin's component for an offset, else 0.
double base(ResponseChannel channel, const Vec3& origin) {
    return kMembers[size_t(channel)] ? 0.0 : origin[offsetComponent(channel)];
}

/// A channel of a simulated response as the phases make it, at any time.
class PhaseChannelTrack final : public Track<double> {
public:
    PhaseChannelTrack(std::shared_ptr<const EscapeResponse> response, ResponseChannel channel)
        : mResponse(std::move(response)), mChannel(channel) {}
    double at(double t) const override {
        return channelValue(mResponse->phasePose(t), mChannel, mResponse->restPosition());
    }
    // Not read from a scene file: the values the response's phases compute, as data.
    TrackKind kind() const override { return TrackKind::Data; }

private:
    std::shared_ptr<const EscapeResponse> mResponse;
    ResponseChannel mChannel;
};

}  // namespace

double channelValue(const AnemonePose& pose, ResponseChannel channel, const Vec3& origin) {
    return member(pose, channel) - base(channel, origin);
}

void setChannel(AnemonePose& pose, ResponseChannel channel, double value, const Vec3& origin) {
    member(pose, channel) = base(channel, origin) + value;
}

ScalarTrack channelTrack(std::shared_ptr<const EscapeResponse> response, ResponseChannel channel) {
    if (const ScalarTrack& keyed = response->settings().tracks[size_t(channel)]) return keyed;
    return std::make_shared<PhaseChannelTrack>(std::move(response), channel);
}

}  // namespace blobflow
