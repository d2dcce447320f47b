#include "nodes/creatures/response_channels.h"

#include "nodes/creatures/escape_response.h"

namespace blobflow {

namespace {

/// The pose's member that holds the channel (the position's component for an offset).
template <typename Pose>
auto& member(Pose& pose, ResponseChannel channel) {
    switch (channel) {
        case ResponseChannel::Closure:
            return pose.closure;
        case ResponseChannel::Withdrawal:
            return pose.withdrawal;
        case ResponseChannel::Stretch:
            return pose.stretch;
        case ResponseChannel::RadialScale:
            return pose.radialScale;
        case ResponseChannel::OralDiscScale:
            return pose.oralDiscScale;
        case ResponseChannel::TentacleLength:
            return pose.tentacleLength;
        case ResponseChannel::PedalScale:
            return pose.pedalScale;
        case ResponseChannel::PedalDome:
            return pose.pedalDome;
        case ResponseChannel::OffsetX:
            return pose.position.x;
        case ResponseChannel::OffsetY:
            return pose.position.y;
        case ResponseChannel::OffsetZ:
            return pose.position.z;
        case ResponseChannel::SpinDegrees:
            return pose.spinDegrees;
        case ResponseChannel::BendDegrees:
            return pose.bendDegrees;
        case ResponseChannel::BendDirectionDegrees:
            return pose.bendDirectionDegrees;
        case ResponseChannel::FallDegrees:
            return pose.fallDegrees;
        case ResponseChannel::TentacleNoise:
            break;
    }
    return pose.tentacleNoise;
}

/// What the channel is measured from: the origin's component for an offset, else 0.
double base(ResponseChannel channel, const Vec3& origin) {
    switch (channel) {
        case ResponseChannel::OffsetX:
            return origin.x;
        case ResponseChannel::OffsetY:
            return origin.y;
        case ResponseChannel::OffsetZ:
            return origin.z;
        default:
            return 0.0;
    }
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
