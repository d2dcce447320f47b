// Noise tracks: seeded, smooth, reproducible fractal gradient noise over time.
#pragma once

#include "nodes/tracks/track.h"

#include <cstdint>

namespace blobflow {

/// Settings of a noise track.
struct NoiseSettings {
    uint64_t seed = 1;       ///< the same seed gives the same values on every machine
    double amplitude = 1.0;  ///< peak deviation from `offset` is at most amplitude
    double frequency = 1.0;  ///< features per second of the first octave, > 0
    int octaves = 1;         ///< >= 1; each octave doubles the frequency, halves the amplitude
};

/// 1D gradient (Perlin) noise in [-1, 1], C2 smooth (quintic fade), zero at integers.
/// Reproducible: a pure function of (seed, x).
double gradientNoise1D(uint64_t seed, double x);

/// 3D value noise in [-1, 1]: seeded values at the integer lattice, blended by the quintic fade
/// (C2 smooth). Reproducible: a pure function of (seed, p). For procedural textures.
double valueNoise3D(uint64_t seed, const Vec3& p);

/// offset + amplitude * normalised fractal sum of octaves. For vectors each component has its own
/// seed (seed, seed + 1, seed + 2), so components vary independently.
template <typename T>
class NoiseTrack final : public Track<T> {
public:
    /// @throw ValueError for a frequency or octaves outside their fields' ranges (track_kinds.h).
    NoiseTrack(NoiseSettings settings, T offset);
    T at(double t) const override;
    TrackKind kind() const override { return TrackKind::Noise; }

private:
    double channel(uint64_t seed, double t) const;

    NoiseSettings mSettings;
    T mOffset;
};

extern template class NoiseTrack<double>;
extern template class NoiseTrack<Vec3>;

}  // namespace blobflow
