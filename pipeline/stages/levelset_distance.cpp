#include "pipeline/stages/levelset_distance.h"

#include "core/interrupt.h"

#include <openvdb/tools/Prune.h>
#include <openvdb/tree/LeafManager.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <unordered_map>
#include <utility>
#include <vector>

namespace blobflow {

namespace {

using openvdb::Coord;
using openvdb::Index;
using LeafT = openvdb::FloatTree::LeafNodeType;
using Mask = LeafT::NodeMaskType;
constexpr int kDim = static_cast<int>(LeafT::DIM);  // 8

// A band voxel's surface point, relative to the voxel, is kept in the voxel's own value slot
// while the band grows (so the step needs no second grid): each component in 1/128 voxel, 10
// bits, two's complement, which holds -4 to +3.99 voxels.
constexpr float kSteps = 128.0f;
constexpr int kMaxStep = 511;

/// A surface point relative to a voxel, in voxels.
struct Offset {
    float x, y, z;
};

/// std::lround(v * kSteps) without the library call, for |v| < 2^15 voxels: v * 128 and the
/// added half are exact in float there, so truncation rounds halves away from zero as lround
/// does.
inline int toSteps(float v) {
    const float s = v * kSteps;
    return int(s + (s >= 0.0f ? 0.5f : -0.5f));
}

inline bool pack(const Offset& o, uint32_t& word) {
    const int qx = toSteps(o.x), qy = toSteps(o.y), qz = toSteps(o.z);
    if (std::max({std::abs(qx), std::abs(qy), std::abs(qz)}) > kMaxStep) return false;
    word = uint32_t(qx & 1023) | uint32_t(qy & 1023) << 10 | uint32_t(qz & 1023) << 20;
    return true;
}

/// The packed component at bit `shift`, in 1/128 voxel: its 10 bits moved to the top of the
/// word, then sign-extended back down.
template <int shift>
int stepsOf(uint32_t w) {
    return int32_t(w << (22 - shift)) >> 22;
}

Offset unpack(uint32_t w) {
    return {float(stepsOf<0>(w)) / kSteps, float(stepsOf<10>(w)) / kSteps,
            float(stepsOf<20>(w)) / kSteps};
}

uint32_t wordAt(const float* buffer, Index n) {
    uint32_t w;
    std::memcpy(&w, buffer + n, sizeof w);
    return w;
}

void setWord(float* buffer, Index n, uint32_t w) { std::memcpy(buffer + n, &w, sizeof w); }

/// Four floats operated on together (GCC's and Clang's vector extension: SIMD where the target
/// has it, SSE2 on every x86-64), one per voxel of half a row of a leaf.
constexpr int kLanes = 4;
typedef float Lanes __attribute__((vector_size(kLanes * sizeof(float))));
typedef int32_t Steps __attribute__((vector_size(kLanes * sizeof(int32_t))));  // same lanes, ints
typedef uint32_t Words __attribute__((vector_size(kLanes * sizeof(uint32_t))));
constexpr int kPad = kDim + 2;  // a leaf and a shell of one voxel

Lanes lanesAt(const float* p) {
    Lanes v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

/// unpack() of kLanes consecutive voxels' words at once, into x, y and z arrays; `far` for the
/// voxels whose bit of `inBand` (bit l for voxel l) is off.
void unpackLanes(const float* words, unsigned inBand, float far, float* xs, float* ys, float* zs) {
    Words w;
    std::memcpy(&w, words, sizeof w);
    const Steps lane = {0, 1, 2, 3};
    const auto on = ((Steps{} + int32_t(inBand)) >> lane & 1) != 0;
    // Each component's 10 bits to the top of the word, then sign-extended back down.
    auto component = [&](int shift) {
        const Lanes v = __builtin_convertvector(Steps(w << (22 - shift)) >> 22, Lanes) / kSteps;
        return on ? v : Lanes{} + far;
    };
    const Lanes x = component(0), y = component(10), z = component(20);
    std::memcpy(xs, &x, sizeof x);
    std::memcpy(ys, &y, sizeof y);
    std::memcpy(zs, &z, sizeof z);
}

/// Neighbour k (0..26, 13 itself) of a 3^3 neighbourhood, as a step (dx, dy, dz) in {-1, 0, 1}^3:
/// k = 9 (dx + 1) + 3 (dy + 1) + dz + 1. Used for leaves and for voxels.
Coord neighbourDelta(int k) { return Coord(k / 9 - 1, k / 3 % 3 - 1, k % 3 - 1); }

/// The origin of neighbour k of the 3^3 leaves around a leaf at `origin`.
Coord neighbourOrigin(const Coord& origin, int k) {
    const Coord d = neighbourDelta(k);
    return origin.offsetBy(d.x() * kDim, d.y() * kDim, d.z() * kDim);
}

/// The leaves of the grid with, for each, the index of each of its 27 neighbours (itself at 13,
/// -1 where the grid has no leaf), so that a voxel's neighbours are read without tree lookups.
struct LeafTable {
    std::vector<LeafT*> leaves;
    std::vector<float*> buffers;
    std::vector<std::array<int32_t, 27>> neighbours;

    explicit LeafTable(openvdb::FloatTree& tree) {
        openvdb::tree::LeafManager<openvdb::FloatTree> manager(tree);
        leaves.resize(manager.leafCount());
        buffers.resize(leaves.size());
        std::unordered_map<const LeafT*, int32_t> index;
        index.reserve(leaves.size());
        for (size_t i = 0; i < leaves.size(); ++i) {
            leaves[i] = &manager.leaf(i);
            buffers[i] = leaves[i]->buffer().data();
            index.emplace(leaves[i], int32_t(i));
        }
        neighbours.resize(leaves.size());
        tbb::parallel_for(size_t(0), leaves.size(), [&](size_t i) {
            openvdb::tree::ValueAccessor<const openvdb::FloatTree> acc(tree);
            for (int k = 0; k < 27; ++k) {
                const LeafT* leaf = acc.probeConstLeaf(neighbourOrigin(leaves[i]->origin(), k));
                neighbours[i][k] = leaf ? index.at(leaf) : -1;
            }
        });
    }

    /// The leaf and offset of local coordinates (x, y, z) of leaf i, each in [-1, 8]; false
    /// where that leaf is absent.
    bool locate(size_t i, int x, int y, int z, int32_t& leaf, Index& offset) const {
        // x >> 3 is -1, 0 or 1 for x in [-1, 8]; x & 7 wraps into the neighbour.
        leaf = neighbours[i][((x >> 3) + 1) * 9 + ((y >> 3) + 1) * 3 + ((z >> 3) + 1)];
        offset = Index((x & 7) << 6 | (y & 7) << 3 | (z & 7));
        return leaf >= 0;
    }
};

void localCoord(Index n, int& x, int& y, int& z) {
    x = int(n >> 6);
    y = int((n >> 3) & 7);
    z = int(n & 7);
}

/// Per leaf: the inside voxels (value < 0), then the crossing voxels (a face neighbour of the
/// other sign) with their surface points, packed. Reads values only.
struct Crossings {
    std::vector<Mask> inside, crossing;
    std::vector<std::vector<std::pair<Index, uint32_t>>> words;
};

// Masks by whole words: word x of a leaf's mask holds its voxels (x, y, z), bit 8 y + z.
constexpr uint64_t kLowZ = 0x0101010101010101ull, kHighZ = 0x8080808080808080ull;

/// Word w's bits moved so that bit (y, z) holds the voxel (y, z + dz), for dz in {-1, 0, 1};
/// `next` is the same word of the leaf beyond in z (toward dz).
uint64_t zShift(uint64_t w, uint64_t next, int dz) {
    if (dz > 0) return ((w >> 1) & ~kHighZ) | ((next & kLowZ) << 7);
    if (dz < 0) return ((w << 1) & ~kLowZ) | ((next & kHighZ) >> 7);
    return w;
}

/// The same in y: bit (y, z) holds the voxel (y + dy, z).
uint64_t yShift(uint64_t w, uint64_t next, int dy) {
    if (dy > 0) return (w >> 8) | (next << 56);
    if (dy < 0) return (w << 8) | (next >> 56);
    return w;
}

/// A leaf's crossing voxels: its inside bits differ from a face neighbour's. insideOf(k) is the
/// inside mask of neighbour k of the 3^3 leaves around (13: the leaf itself).
template <class MaskOf>
Mask crossingMask(MaskOf insideOf) {
    auto word = [&](int k, int x) { return insideOf(k).template getWord<uint64_t>(Index(x)); };
    Mask out;
    for (int x = 0; x < kDim; ++x) {
        const uint64_t w = word(13, x);
        const uint64_t neighbours[6] = {
            zShift(w, word(14, x), 1),
            zShift(w, word(12, x), -1),  // +z, -z
            yShift(w, word(16, x), 1),
            yShift(w, word(10, x), -1),                    // +y, -y
            x < kDim - 1 ? word(13, x + 1) : word(22, 0),  // +x
            x > 0 ? word(13, x - 1) : word(4, kDim - 1),   // -x
        };
        uint64_t c = 0;
        for (uint64_t n : neighbours) c |= w ^ n;
        out.getWord<uint64_t>(Index(x)) = c;
    }
    return out;
}

/// Every leaf's mask dilated by one voxel (26-neighbourhood), separably: in z, then y, then x,
/// each pass reading the previous one's masks of the neighbour leaves. A leaf the sampling did
/// not keep reads as empty: it is more than 4 voxels from the surface, so only voxels beyond the
/// band lose a neighbour through it. (OpenVDB's dilateActiveValues would build a new mask tree
/// for each layer, which took as long as the layer's own work.)
std::vector<Mask> dilated(const LeafTable& t, const std::vector<Mask>& masks) {
    static const Mask none(false);
    auto pass = [&](const std::vector<Mask>& in, int axis) {
        std::vector<Mask> out(in.size());
        tbb::parallel_for(size_t(0), in.size(), [&](size_t i) {
            auto side = [&](int d) -> const Mask& {  // the neighbour leaf d along the axis
                const int32_t j = t.neighbours[i][13 + d * (axis == 0 ? 9 : axis == 1 ? 3 : 1)];
                return j >= 0 ? in[j] : none;
            };
            const Mask &here = in[i], &up = side(1), &down = side(-1);
            for (int x = 0; x < kDim; ++x) {
                const uint64_t w = here.getWord<uint64_t>(Index(x));
                uint64_t r = w;
                if (axis == 2)
                    r |= zShift(w, up.getWord<uint64_t>(Index(x)), 1) |
                         zShift(w, down.getWord<uint64_t>(Index(x)), -1);
                else if (axis == 1)
                    r |= yShift(w, up.getWord<uint64_t>(Index(x)), 1) |
                         yShift(w, down.getWord<uint64_t>(Index(x)), -1);
                else
                    r |= (x < kDim - 1 ? here.getWord<uint64_t>(Index(x + 1))
                                       : up.getWord<uint64_t>(0)) |
                         (x > 0 ? here.getWord<uint64_t>(Index(x - 1))
                                : down.getWord<uint64_t>(Index(kDim - 1)));
                out[i].getWord<uint64_t>(Index(x)) = r;
            }
        });
        return out;
    };
    return pass(pass(pass(masks, 2), 1), 0);
}

/// The inside and crossing masks of every leaf, and each crossing voxel's surface point.
/// (Over 80 lines: two passes whose bodies are the per-leaf kernels of the level-set stage's
/// distance step, kept whole with the accessor and the value lookup they share.)
Crossings findCrossings(const LeafTable& t, const openvdb::FloatTree& tree,
                        openvdb::util::NullInterrupter* interrupter) {
    const size_t count = t.leaves.size();
    Crossings c;
    c.inside.resize(count);
    c.crossing.resize(count);
    c.words.resize(count);
    tbb::parallel_for(size_t(0), count, [&](size_t i) {
        for (Index x = 0; x < Index(kDim); ++x) {  // a mask word (64 voxels) at a time
            const float* v = t.buffers[i] + 64 * x;
            uint64_t inside = 0;
            for (int b = 0; b < 64; ++b) inside |= uint64_t(v[b] < 0.0f) << b;
            c.inside[i].getWord<uint64_t>(x) = inside;
        }
    });
    static const Mask allInside(true), allOutside(false);
    tbb::parallel_for(size_t(0), count, [&](size_t i) {
        if (i % 64 == 0) throwIfInterrupted(interrupter);  // TBB cancels the loop, rethrows here
        openvdb::tree::ValueAccessor<const openvdb::FloatTree> acc(tree);
        const Coord origin = t.leaves[i]->origin();
        // The neighbours' inside masks; where the grid has a tile, all of its sign.
        const Mask* tileInside[27];
        for (int k = 0; k < 27; ++k) {
            const int32_t j = t.neighbours[i][k];
            tileInside[k] = j >= 0                                            ? &c.inside[j]
                            : acc.getValue(neighbourOrigin(origin, k)) < 0.0f ? &allInside
                                                                              : &allOutside;
        }
        c.crossing[i] = crossingMask([&](int k) -> const Mask& { return *tileInside[k]; });
        c.words[i].reserve(c.crossing[i].countOn());
        // The value at local (x, y, z) in [-1, 8]^3; an absent leaf's from its tile (sign only).
        const float* v = t.buffers[i];
        auto valueAt = [&](int x, int y, int z) {
            if (unsigned(x | y | z) < unsigned(kDim))
                return v[x << 6 | y << 3 | z];  // this leaf: most
            int32_t leaf;
            Index off;
            if (t.locate(i, x, y, z, leaf, off)) return t.buffers[leaf][off];
            return acc.getValue(origin.offsetBy(x, y, z));
        };
        for (auto it = c.crossing[i].beginOn(); it; ++it) {
            const Index n = it.pos();
            int x, y, z;
            localCoord(n, x, y, z);
            const float phi = v[n];
            const bool in = phi < 0.0f;
            // Per axis, the nearer crossing toward a neighbour of the other sign: its fraction t of
            // the way there (linear interpolation of T - f) and its direction.
            float frac[3] = {0.0f, 0.0f, 0.0f};
            int dir[3] = {0, 0, 0};
            for (int a = 0; a < 3; ++a)
                for (int d = -1; d <= 1; d += 2) {
                    const float other =
                        valueAt(x + (a == 0 ? d : 0), y + (a == 1 ? d : 0), z + (a == 2 ? d : 0));
                    if ((other < 0.0f) == in) continue;
                    const float f = phi / (phi - other);  // in [0, 1]: the signs differ
                    if (dir[a] == 0 || f < frac[a]) {
                        frac[a] = f;
                        dir[a] = d;
                    }
                }
            // The plane through the crossings on the axes: its point nearest the voxel is
            // d^2 (dir_a / frac_a) along each axis, with 1 / d^2 = sum of 1 / frac_a^2.
            // A crossing at the voxel itself (fraction 0) puts the point there.
            bool onSurface = false;
            for (int a = 0; a < 3; ++a) onSurface = onSurface || (dir[a] && frac[a] == 0.0f);
            Offset o{0.0f, 0.0f, 0.0f};
            if (!onSurface) {
                float inv = 0.0f;
                for (int a = 0; a < 3; ++a)
                    if (dir[a]) inv += 1.0f / (frac[a] * frac[a]);
                const float d2 = 1.0f / inv;
                o = {dir[0] ? d2 * dir[0] / frac[0] : 0.0f, dir[1] ? d2 * dir[1] / frac[1] : 0.0f,
                     dir[2] ? d2 * dir[2] / frac[2] : 0.0f};
            }
            uint32_t w = 0;
            pack(o, w);  // |o| <= 1 voxel: always fits
            c.words[i].emplace_back(n, w);
        }
    });
    return c;
}

/// For kLanes consecutive voxels of a row of the padded block (block index `at`, of the first):
/// of each one's 27 neighbours' surface points (seen from the voxel, in voxels), the nearest
/// and the second nearest. Each is a key: the squared distance with its 5 lowest mantissa bits
/// replaced by the neighbour's index k (neighbourDelta). Keys of non-negative
/// floats order as the distances do (to 2^-18 relative) and break ties by k, so plain min and
/// max keep the two nearest, without branches.
struct Nearest {
    Lanes best, second;
};

constexpr uint32_t kIndexBits = 31;  // the key's low bits holding k (0 to 26)

int neighbourOf(float key) {
    uint32_t bits;
    std::memcpy(&bits, &key, sizeof bits);
    return int(bits & kIndexBits);
}

/// Neighbour k's step in the padded block.
int neighbourStep(int k) {
    const Coord d = neighbourDelta(k);
    return (d.x() * kPad + d.y()) * kPad + d.z();
}

Nearest nearestTwo(const float* xs, const float* ys, const float* zs, int at) {
    auto min = [](Lanes a, Lanes b) { return a < b ? a : b; };  // minps
    auto max = [](Lanes a, Lanes b) { return a > b ? a : b; };  // maxps
    Nearest r;
    r.best = r.second = Lanes{} + std::numeric_limits<float>::infinity();
#pragma GCC unroll 27  // every neighbour's step and delta a constant
    for (int k = 0; k < 27; ++k) {
        if (k == 13) continue;  // the voxel itself: a candidate, never in the band
        const Coord d = neighbourDelta(k);
        const int n = at + neighbourStep(k);
        const Lanes rx = lanesAt(xs + n) + float(d.x()), ry = lanesAt(ys + n) + float(d.y()),
                    rz = lanesAt(zs + n) + float(d.z());
        const Lanes d2 = rx * rx + ry * ry + rz * rz;
        const Lanes key = Lanes((Words(d2) & ~kIndexBits) | uint32_t(k));  // bit casts
        // The second nearest of (best, second, key) is min(second, max(best, key)).
        r.second = min(r.second, max(r.best, key));
        r.best = min(r.best, key);
    }
    return r;
}

/// One layer: each voxel of a leaf next to the frontier (26-neighbourhood) and not yet in the
/// band takes, of its band neighbours' surface points, the one nearest it (moved along the
/// chord to the second nearest), and joins `added`; voxels whose point is 4 voxels or more away
/// along an axis are left out. Only voxels of `band` are read, and this pass does not write
/// them, so the result is the same at any thread count.
/// (Over 80 lines: one TBB body, the distance step's hot loop, whose three phases (the
/// candidates' range, the 10^3 block of points, the nearest-two search) share the block's three
/// aligned stack arrays; kept whole so that nothing of the vectorised search crosses a call.)
void growLayer(const LeafTable& t, const std::vector<Mask>& band, const std::vector<Mask>& frontier,
               std::vector<Mask>& added, openvdb::util::NullInterrupter* interrupter) {
    const std::vector<Mask> next = dilated(t, frontier);
    // The leaf and a shell of one voxel, as a 10^3 block of surface points relative to each
    // voxel, so the 26 neighbours are fixed steps. A voxel not in the band holds a point kFar
    // voxels away, which no comparison below lets through (no branch on membership).
    constexpr float kFar = 1000.0f, kNear2 = 100.0f;  // band points are within 8 voxels
    tbb::parallel_for(size_t(0), t.leaves.size(), [&](size_t i) {
        if (i % 64 == 0) throwIfInterrupted(interrupter);
        added[i].setOff();
        Mask candidates = next[i];
        candidates -= band[i];
        if (candidates.isOff()) return;
        // Only the part of the block around the candidates is read: their range in x, y and z.
        int lo[3] = {kDim, kDim, kDim}, hi[3] = {-1, -1, -1};
        uint64_t any = 0;
        for (int x = 0; x < kDim; ++x)
            if (const uint64_t w = candidates.getWord<uint64_t>(Index(x))) {
                lo[0] = std::min(lo[0], x), hi[0] = x;
                any |= w;
            }
        for (int b = 0; b < kDim; ++b) {
            if ((any >> (8 * b)) & 0xFF) lo[1] = std::min(lo[1], b), hi[1] = b;  // byte b: y = b
            if (any & (kLowZ << b))
                lo[2] = std::min(lo[2], b), hi[2] = b;  // bit b of each byte: z = b
        }
        // The block in three arrays (x, y and z of the points), so that a row's 8 voxels are
        // searched together below.
        constexpr int kSize = kPad * kPad * kPad;
        alignas(32) float bxs[kSize], bys[kSize], bzs[kSize];
        auto put = [&](int at, const Offset& o) { bxs[at] = o.x, bys[at] = o.y, bzs[at] = o.z; };
        const Offset far{kFar, kFar, kFar};
        // One row of the block at a time: (x, y) fixed, z from -1 to 8. Its middle (z 0 to 7) is
        // one byte of a band mask, in one leaf; its ends are in the leaves beyond in z.
        auto point = [&](int32_t leaf, Index off) {
            return band[size_t(leaf)].isOn(off) ? unpack(wordAt(t.buffers[size_t(leaf)], off))
                                                : far;
        };
        for (int px = lo[0]; px <= hi[0] + 2; ++px)
            for (int py = lo[1]; py <= hi[1] + 2; ++py) {
                const int row = (px * kPad + py) * kPad;
                int32_t leaf;
                Index off;
                if (t.locate(i, px - 1, py - 1, 0, leaf, off)) {
                    const unsigned bits =
                        unsigned(band[size_t(leaf)].getWord<uint64_t>(off >> 6) >> (off & 63)) &
                        0xFFu;
                    const float* words = t.buffers[size_t(leaf)] + off;
                    for (int h = 0; h < kDim; h += kLanes)
                        unpackLanes(words + h, bits >> h, kFar, bxs + row + 1 + h,
                                    bys + row + 1 + h, bzs + row + 1 + h);
                } else {
                    for (int z = 0; z < kDim; ++z) put(row + z + 1, far);
                }
                put(row, lo[2] == 0 && t.locate(i, px - 1, py - 1, -1, leaf, off) ? point(leaf, off)
                                                                                  : far);
                put(row + kPad - 1,
                    hi[2] == kDim - 1 && t.locate(i, px - 1, py - 1, kDim, leaf, off)
                        ? point(leaf, off)
                        : far);
            }
        // Each row of candidates, half a row at a time, a lane per z: every voxel takes the
        // nearest and second nearest of its 26 neighbours' points, in the neighbours' order, the
        // first of equals (as a scalar loop with strict comparisons would).
        for (int x = lo[0]; x <= hi[0]; ++x)
            for (int y = lo[1]; y <= hi[1]; ++y) {
                const unsigned lanes =
                    unsigned(candidates.getWord<uint64_t>(Index(x)) >> (8 * y)) & 0xFFu;
                if (!lanes) continue;
                Nearest rows[kDim / kLanes];
                for (int h = 0; h < kDim / kLanes; ++h)
                    if ((lanes >> (h * kLanes)) & ((1u << kLanes) - 1))
                        rows[h] = nearestTwo(bxs, bys, bzs,
                                             ((x + 1) * kPad + (y + 1)) * kPad + 1 + h * kLanes);
                for (int z = 0; z < kDim; ++z) {
                    if (!((lanes >> z) & 1)) continue;
                    const Nearest& r = rows[z / kLanes];
                    const int l = z % kLanes, centre = ((x + 1) * kPad + (y + 1)) * kPad + 1 + z;
                    // Neighbour k's point seen from this voxel, as nearestTwo computed it.
                    auto seen = [&](int k, float& px, float& py, float& pz) {
                        const int n = centre + neighbourStep(k);
                        const Coord d = neighbourDelta(k);
                        px = bxs[n] + float(d.x()), py = bys[n] + float(d.y()),
                        pz = bzs[n] + float(d.z());
                    };
                    // The points are about a voxel apart on the surface, so the nearest can be half
                    // a voxel off to the side: the chord to the second nearest, when it is a
                    // neighbouring point (under 1.5 voxels away), follows the surface between them.
                    float px, py, pz;
                    seen(neighbourOf(r.best[l]), px, py, pz);
                    if (r.second[l] < kNear2) {
                        float sx, sy, sz;
                        seen(neighbourOf(r.second[l]), sx, sy, sz);
                        const float ex = sx - px, ey = sy - py, ez = sz - pz,
                                    e2 = ex * ex + ey * ey + ez * ez;
                        if (e2 > 0.0f && e2 < 2.25f) {
                            const float u =
                                std::clamp(-(px * ex + py * ey + pz * ez) / e2, 0.0f, 1.0f);
                            px += u * ex, py += u * ey, pz += u * ez;
                        }
                    }
                    uint32_t packed;
                    const Index n = Index(x << 6 | y << 3 | z);
                    if (r.best[l] < kNear2 && pack({px, py, pz}, packed)) {
                        setWord(t.buffers[i], n, packed);
                        added[i].setOn(n);
                    }
                }
            }
    });
}

size_t maskBytes(size_t leaves) { return leaves * sizeof(Mask); }

}  // namespace

openvdb::FloatGrid::Ptr distancesFromSamples(openvdb::FloatGrid::Ptr grid, float background,
                                             int halfWidthVoxels, size_t* peakBytes,
                                             openvdb::util::NullInterrupter* interrupter) {
    openvdb::FloatTree& tree = grid->tree();
    const LeafTable table(tree);
    const size_t count = table.leaves.size();
    throwIfInterrupted(interrupter);
    Crossings c = findCrossings(table, tree, interrupter);
    throwIfInterrupted(interrupter);
    size_t crossings = 0;
    for (const Mask& m : c.crossing) crossings += m.countOn();
    if (crossings == 0) return nullptr;
    auto raisePeak = [&](size_t extra) {
        if (peakBytes)
            *peakBytes =
                std::max(*peakBytes, size_t(grid->memUsage()) + maskBytes(3 * count) + extra);
    };
    raisePeak(crossings * sizeof(std::pair<Index, uint32_t>));

    // From here on the crossing voxels' slots hold their surface points; the other values are
    // not read again (their signs are in c.inside).
    for (size_t i = 0; i < count; ++i) {
        for (const auto& [n, w] : c.words[i]) setWord(table.buffers[i], n, w);
        std::vector<std::pair<Index, uint32_t>>().swap(c.words[i]);
    }
    std::vector<Mask> band = c.crossing, frontier = std::move(c.crossing), added(count);

    // h layers: every voxel less than h voxels from the surface is at most h steps (26-
    // neighbourhood) from a crossing voxel, since the surface's cell has a crossing corner.
    for (int layer = 1; layer <= halfWidthVoxels; ++layer) {
        throwIfInterrupted(interrupter);
        growLayer(table, band, frontier, added, interrupter);
        for (size_t i = 0; i < count; ++i) band[i] |= added[i];
        std::swap(frontier, added);
    }

    // Distances, signs and the band's topology; voxels at the half width or farther inactive.
    const float dx = float(grid->transform().voxelSize()[0]);
    tbb::parallel_for(size_t(0), count, [&](size_t i) {
        if (i % 64 == 0) throwIfInterrupted(interrupter);
        Mask active;
        // A mask word (64 voxels) at a time: the band's distances from their surface points
        // first, as writing the signed values overwrites those.
        for (Index x = 0; x < Index(kDim); ++x) {
            float* v = table.buffers[i] + 64 * x;
            const uint64_t inside = c.inside[i].getWord<uint64_t>(x);
            float d[64];
            std::fill(d, d + 64, background);
            for (uint64_t on = band[i].getWord<uint64_t>(x); on; on &= on - 1) {
                const int b = __builtin_ctzll(on);  // the lowest voxel left
                const Offset o = unpack(wordAt(v, Index(b)));
                d[b] = std::min(background, dx * std::sqrt(o.x * o.x + o.y * o.y + o.z * o.z));
            }
            uint64_t on = 0;
            for (int b = 0; b < 64; ++b) {
                on |= uint64_t(d[b] < background) << b;
                // An inside voxel on the surface itself stays below 0: -0 would read as outside.
                v[b] =
                    (inside >> b & 1) ? -std::max(d[b], std::numeric_limits<float>::min()) : d[b];
            }
            active.getWord<uint64_t>(x) = on;
        }
        table.leaves[i]->setValueMask(active);
    });
    openvdb::tools::pruneLevelSet(tree);
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    return grid;
}

}  // namespace blobflow
