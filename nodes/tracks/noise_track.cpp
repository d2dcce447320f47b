#include "nodes/tracks/noise_track.h"

#include "core/value_error.h"
#include "nodes/tracks/track_kinds.h"

#include <cmath>
#include <type_traits>

namespace blobflow {

namespace {

// SplitMix64: a well-mixed hash of the lattice point, so gradients are reproducible anywhere.
uint64_t mix(uint64_t x) {
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
}

double latticeGradient(uint64_t seed, int64_t i) {
    const uint64_t h = mix(seed * 0x632be59bd9b4e019ULL ^ mix(static_cast<uint64_t>(i)));
    return (double(h >> 11) / double(1ULL << 53)) * 2.0 - 1.0;  // uniform in [-1, 1)
}

double fade(double t) { return t * t * t * (t * (t * 6 - 15) + 10); }

}  // namespace

double gradientNoise1D(uint64_t seed, double x) {
    const double fl = std::floor(x);
    const int64_t i = static_cast<int64_t>(fl);
    const double f = x - fl;
    const double a = latticeGradient(seed, i) * f;
    const double b = latticeGradient(seed, i + 1) * (f - 1.0);
    // Each ramp is at most 1/2 in magnitude where the fade weights it: scale the result to [-1, 1].
    return 2.0 * (a + (b - a) * fade(f));
}

namespace {

/// The seeded values at the 8 corners of one lattice cell, x fastest: corner (dx, dy, dz) at
/// dx + 2 dy + 4 dz.
struct LatticeCell {
    uint64_t seed = 0;
    int64_t ix = 0, iy = 0, iz = 0;
    bool known = false;
    double corner[8] = {};
};

void hashCorners(LatticeCell& c) {
    // The hash of a lattice point: yz(dy, dz), hashed once for both x neighbours, then x.
    for (int64_t dz = 0; dz < 2; ++dz)
        for (int64_t dy = 0; dy < 2; ++dy) {
            const uint64_t hashYz =
                mix(uint64_t(c.iy + dy) * 0xc2b2ae3d27d4eb4fULL ^ uint64_t(c.iz + dz));
            for (int64_t dx = 0; dx < 2; ++dx) {
                const uint64_t h =
                    mix(c.seed ^ mix(uint64_t(c.ix + dx) * 0x9e3779b97f4a7c15ULL ^ hashYz));
                c.corner[dx + 2 * dy + 4 * dz] = (double(h >> 11) / double(1ULL << 53)) * 2.0 - 1.0;
            }
        }
}

}  // namespace

double valueNoise3D(uint64_t seed, const Vec3& p) {
    const double fx = std::floor(p.x), fy = std::floor(p.y), fz = std::floor(p.z);
    const int64_t ix = int64_t(fx), iy = int64_t(fy), iz = int64_t(fz);
    const double u = fade(p.x - fx), v = fade(p.y - fy), w = fade(p.z - fz);
    // The last cell of each of two seeds, per thread: neighbouring voxels of a grid mostly fall
    // in the same cell (a texture's octaves have seeds s and s + 1), and hashing its corners
    // was most of the cost. The values are the same whether hashed now or remembered.
    thread_local LatticeCell last[2];
    LatticeCell& c = last[seed & 1];
    if (!c.known || c.seed != seed || c.ix != ix || c.iy != iy || c.iz != iz) {
        c.seed = seed, c.ix = ix, c.iy = iy, c.iz = iz, c.known = true;
        hashCorners(c);
    }
    const double* k = c.corner;
    auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
    const double x00 = lerp(k[0], k[1], u), x10 = lerp(k[2], k[3], u);
    const double x01 = lerp(k[4], k[5], u), x11 = lerp(k[6], k[7], u);
    return lerp(lerp(x00, x10, v), lerp(x01, x11, v), w);
}

template <typename T>
NoiseTrack<T>::NoiseTrack(NoiseSettings settings, T offset) : mSettings(settings), mOffset(offset) {
    // Checked against the fields the scene reader reads them by: the creatures build noise from
    // C++.
    requireInRange(track_field::kFrequency, settings.frequency, "noise");
    requireInRange(track_field::kOctaves, settings.octaves, "noise");
    if (!std::isfinite(settings.amplitude)) throw ValueError("noise amplitude must be finite");
}

template <typename T>
double NoiseTrack<T>::channel(uint64_t seed, double t) const {
    double sum = 0.0, weight = 1.0, norm = 0.0, freq = mSettings.frequency;
    for (int o = 0; o < mSettings.octaves; ++o) {
        // Each octave has its own seed so that octaves do not line up at t = 0.
        sum += weight * gradientNoise1D(mix(seed + 0x1000u * uint64_t(o)), t * freq);
        norm += weight;
        weight *= 0.5;
        freq *= 2.0;
    }
    return mSettings.amplitude * sum / norm;
}

template <typename T>
T NoiseTrack<T>::at(double t) const {
    if constexpr (std::is_same_v<T, double>) {
        return mOffset + channel(mSettings.seed, t);
    } else {
        return mOffset + Vec3(channel(mSettings.seed, t), channel(mSettings.seed + 1, t),
                              channel(mSettings.seed + 2, t));
    }
}

template class NoiseTrack<double>;
template class NoiseTrack<Vec3>;

}  // namespace blobflow
