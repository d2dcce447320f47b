#include "pipeline/stages/levelset.h"

#include "core/interrupt.h"
#include "nodes/core/material.h"
#include "nodes/eval/flat_tree.h"
#include "pipeline/stages/attribute_grid.h"
#include "pipeline/stages/levelset_distance.h"
#include "pipeline/stages/shell_attributes.h"

#include <openvdb/tools/Prune.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tree/LeafManager.h>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <vector>

namespace blobflow {

namespace {

using openvdb::Coord;
using openvdb::Index;
using LeafT = openvdb::FloatTree::LeafNodeType;
constexpr int kLeafDim = static_cast<int>(LeafT::DIM);  // 8
constexpr int kSubDim = 4;                              // sub-block edge, voxels
using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

int floorDiv(int v) { return v >= 0 ? v / kLeafDim : -((-v + kLeafDim - 1) / kLeafDim); }

/// World box of the voxel centres of the cube of `size` voxels from index o.
Box3 voxelBox(const Coord& o, int size, double dx) {
    const Vec3 lo = Vec3(o.x(), o.y(), o.z()) * dx;
    return {lo, lo + Vec3(size - 1) * dx};
}

/// The index-space cube of 2^k blocks covering [lo, hi] (voxel indices): first block, size.
std::pair<Coord, int> blockCube(const Coord& lo, const Coord& hi) {
    const Coord blo(floorDiv(lo.x()), floorDiv(lo.y()), floorDiv(lo.z()));
    const Coord bhi(floorDiv(hi.x()), floorDiv(hi.y()), floorDiv(hi.z()));
    const int extent = std::max({bhi.x() - blo.x(), bhi.y() - blo.y(), bhi.z() - blo.z()}) + 1;
    int size = 1;
    while (size < extent) size *= 2;
    return {blo, size};
}

/// The reference search for the blocks to sample: recursive octree subdivision of a cube of
/// blocks, keeping cells whose root interval over the cell widened by `margin` metres contains
/// the threshold.
class ReferenceBlockFinder {
public:
    ReferenceBlockFinder(const Node& root, double voxelSize, double margin)
        : mRoot(root), mDx(voxelSize), mMargin(margin) {}

    /// Block origins (voxel index space) covering [lo, hi] (voxel indices), in Morton order.
    std::vector<Coord> find(const Coord& lo, const Coord& hi) {
        const auto [b, size] = blockCube(lo, hi);
        visit(b, size);
        return mBlocks;
    }

private:
    void visit(const Coord& b, int size) {
        const Coord o(b.x() * kLeafDim, b.y() * kLeafDim, b.z() * kLeafDim);
        if (!mRoot.interval(voxelBox(o, size * kLeafDim, mDx).expanded(mMargin))
                 .contains(kThreshold))
            return;
        if (size == 1) {
            mBlocks.push_back(o);
            return;
        }
        const int h = size / 2;
        for (int i = 0; i < 8; ++i)
            visit(b.offsetBy((i & 1) ? h : 0, (i & 2) ? h : 0, (i & 4) ? h : 0), h);
    }

    const Node& mRoot;
    double mDx;
    double mMargin;
    std::vector<Coord> mBlocks;
};

/// A block to sample and the program pruned to it (widened by the margin).
struct Block {
    Coord origin;
    FlatProgram program;
};

/// The same search on the flat tree: each cell prunes its parent's program to itself before its
/// interval, so deep cells evaluate only the primitives near them. The top levels run in
/// parallel; the blocks come out in Morton order whatever the thread count.
class FlatBlockFinder {
public:
    FlatBlockFinder(const FlatTree& tree, double voxelSize, double margin,
                    openvdb::util::NullInterrupter* interrupter)
        : mTree(tree), mDx(voxelSize), mMargin(margin), mInterrupter(interrupter) {}

    std::vector<Block> find(const Coord& lo, const Coord& hi) const {
        const auto [b, size] = blockCube(lo, hi);
        std::vector<Block> out;
        visit(b, size, mTree.program(), out);
        return out;
    }

private:
    void visit(const Coord& b, int size, const FlatProgram& parent, std::vector<Block>& out) const {
        throwIfInterrupted(mInterrupter);
        const Coord o(b.x() * kLeafDim, b.y() * kLeafDim, b.z() * kLeafDim);
        const Box3 box = voxelBox(o, size * kLeafDim, mDx).expanded(mMargin);
        FlatProgram program = mTree.prune(parent, box);
        if (program.empty() || !mTree.interval(program, box).contains(kThreshold)) return;
        if (size == 1) {
            program.shrink_to_fit();  // prune reserves its input's size; thousands are kept
            out.push_back({o, std::move(program)});
            return;
        }
        const int h = size / 2;
        auto child = [&](int i) {
            return b.offsetBy((i & 1) ? h : 0, (i & 2) ? h : 0, (i & 4) ? h : 0);
        };
        if (size < 8) {
            for (int i = 0; i < 8; ++i) visit(child(i), h, program, out);
            return;
        }
        std::array<std::vector<Block>, 8> parts;
        tbb::parallel_for(0, 8, [&](int i) { visit(child(i), h, program, parts[i]); });
        for (auto& p : parts)
            for (Block& blk : p) out.push_back(std::move(blk));
    }

    const FlatTree& mTree;
    double mDx;
    double mMargin;
    openvdb::util::NullInterrupter* mInterrupter;
};

/// What the sampling of blocks gives the conversion: leaves holding T - f at each voxel (or,
/// away from the surface, a value of the right sign), every voxel active, and whether the field
/// crosses the threshold. The leaves are owned here until the conversion takes them.
struct SampledBlocks {
    std::vector<std::unique_ptr<LeafT>> leaves;
    bool crossesThreshold = false;
};

/// The sampled blocks to a narrow-band level set (pipeline/stages/levelset_distance.h). The sampled
/// leaves become a grid of T - f, negative inside like a level set; the distance step reads
/// neighbours across the blocks' edges, so the unsampled regions get the sign of their
/// neighbours (signedFloodFill).
openvdb::FloatGrid::Ptr toLevelSet(SampledBlocks& s, float background, int halfWidthVoxels,
                                   const openvdb::math::Transform::Ptr& transform,
                                   size_t* peakBytes,
                                   openvdb::util::NullInterrupter* interrupter = nullptr) {
    auto approx = openvdb::FloatGrid::create(background);  // outside, far from every primitive
    approx->setTransform(transform);
    for (auto& leaf : s.leaves) approx->tree().addLeaf(leaf.release());
    s.leaves.clear();
    // The tiles get the band's outside and inside values now: the distance step keeps them.
    openvdb::tools::signedFloodFillWithValues(approx->tree(), background, -background);
    return distancesFromSamples(approx, background, halfWidthVoxels, peakBytes, interrupter);
}

/// Checks the settings; the sampling region (voxel indices) of a tree with these bounds.
struct Setup {
    double dx;
    float background;
    double margin;  // metres: the sampled band is one voxel wider than the output band
    openvdb::math::Transform::Ptr transform;
    Coord lo, hi;
};

Setup setUp(const Box3& bounds, const LevelSetSettings& settings) {
    if (!(settings.voxelSize > 0.0)) throw std::invalid_argument("voxel size must be > 0");
    if (settings.halfWidthVoxels < 3) throw std::invalid_argument("half width must be >= 3 voxels");
    openvdb::initialize();
    Setup s;
    s.dx = settings.voxelSize;
    s.background = static_cast<float>(settings.halfWidthVoxels * s.dx);
    s.margin = (settings.halfWidthVoxels + 1) * s.dx;
    s.transform = openvdb::math::Transform::createLinearTransform(s.dx);
    if (!bounds.empty()) {
        const Box3 region = bounds.expanded(s.margin);
        s.lo = Coord(int(std::floor(region.lo.x / s.dx)), int(std::floor(region.lo.y / s.dx)),
                     int(std::floor(region.lo.z / s.dx)));
        s.hi = Coord(int(std::ceil(region.hi.x / s.dx)), int(std::ceil(region.hi.y / s.dx)),
                     int(std::ceil(region.hi.z / s.dx)));
    }
    return s;
}

openvdb::FloatGrid::Ptr finish(openvdb::FloatGrid::Ptr grid, const Setup& s) {
    if (!grid) grid = openvdb::FloatGrid::create(s.background);
    grid->setTransform(s.transform);
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    grid->setName("surface");
    return grid;
}

/// Per-thread scratch of the block sampler.
struct Scratch {
    std::vector<double> stack, values;
    std::vector<Vec3> points;
    std::vector<Interval> leafIntervals;
};

/// Counters of the block sampler, summed over blocks.
struct SampleCounts {
    std::atomic<uint64_t> primitives{0}, voxels{0}, evaluated{0}, signedOnly{0}, zero{0};
};

/// The voxels of a block evaluated so far, by the side of the threshold their field is on. A
/// box holding a voxel of each side contains a crossing (the field is continuous), so its
/// interval test would pass: it is not needed.
class EvaluatedSides {
public:
    void add(const Coord& local, double f) {
        const Index n = LeafT::coordToOffset(local);
        if (f >= kThreshold) mAbove.setOn(n);
        if (f <= kThreshold) mBelow.setOn(n);
    }

    /// Whether the voxels [lo, hi] (block coordinates, clipped to the block) hold both sides.
    bool straddle(Coord lo, Coord hi) const {
        lo.maxComponent(Coord(0));
        hi.minComponent(Coord(kLeafDim - 1));
        // Word x of a leaf mask holds the voxels (x, y, z) at bit 8 y + z.
        const uint64_t z = (uint64_t(2) << hi.z()) - (uint64_t(1) << lo.z());
        uint64_t yz = 0;
        for (int y = lo.y(); y <= hi.y(); ++y) yz |= z << (8 * y);
        uint64_t above = 0, below = 0;
        for (int x = lo.x(); x <= hi.x(); ++x) {
            above |= mAbove.getWord<uint64_t>(Index(x)) & yz;
            below |= mBelow.getWord<uint64_t>(Index(x)) & yz;
        }
        return above && below;
    }

private:
    LeafT::NodeMaskType mAbove, mBelow;
};

/// Samples one block: per 4^3 sub-block, 0 where no primitive reaches it, the sign alone where
/// its interval over the sub-block widened by a voxel excludes the threshold (no voxel of it is
/// next to a crossing), else the same per 2^3 cell, and T - f at the voxels of the cells left,
/// from the sub-block's pruned program. A test is skipped where voxels evaluated before show
/// that it would pass. `out`: the block's leaf buffer (LeafT::SIZE values).
/// (Over 80 lines: the stage's hot loop, its tiers (sub-block, cell, voxel) sharing the counts,
/// the pruned programs and the sides seen so far, which named steps would each have to be given.)
void sampleBlock(const FlatTree& tree, const Block& block, double dx, Scratch& scratch, float* out,
                 float& fmin, float& fmax, SampleCounts& counts) {
    const double widen = 1.001 * dx;  // a neighbour's centre, against rounding
    const FlatProgram program = tree.prune(
        block.program, voxelBox(block.origin, kLeafDim, dx).expanded(widen), /*byInterval=*/true);
    constexpr int kCell = 8;
    scratch.stack.resize(std::max<size_t>(1, tree.maxStack()) * kCell);
    scratch.values.resize(kCell);
    scratch.points.resize(kCell);
    const float T = float(kThreshold);
    uint64_t primitives = 0, voxels = 0, evaluated = 0, signedOnly = 0, zero = 0;
    EvaluatedSides sides;
    // The same field value at the voxels [lo, lo + size)^3 (block coordinates), not evaluated.
    auto fill = [&](const Coord& lo, int size, double value) {
        const float f = float(value);
        for (int x = 0; x < size; ++x)
            for (int y = 0; y < size; ++y)
                for (int z = 0; z < size; ++z)
                    out[LeafT::coordToOffset(lo.offsetBy(x, y, z))] = T - f;
        fmin = std::min(fmin, f);
        fmax = std::max(fmax, f);
    };
    // A bound of the interval on the side it lies on: it gives the voxels their sign.
    auto side = [](const Interval& iv) { return iv.lo > kThreshold ? iv.lo : iv.hi; };
    for (int s = 0; s < 8; ++s) {
        const Coord local =
            Coord((s & 1) ? kSubDim : 0, (s & 2) ? kSubDim : 0, (s & 4) ? kSubDim : 0);
        const Coord so = block.origin + local;
        const Box3 box = voxelBox(so, kSubDim, dx), widened = box.expanded(widen);
        const FlatProgram wide = tree.prune(program, widened);
        if (wide.empty()) {
            ++zero;
            fill(local, kSubDim, 0.0);
            continue;
        }
        const Coord around(1);  // the box widened by a voxel, in voxels
        bool tested = false;    // then scratch.leafIntervals holds wide's leaves' intervals
        if (!sides.straddle(local - around, local.offsetBy(kSubDim))) {
            const Interval iv = tree.interval(wide, widened, &scratch.leafIntervals);
            tested = true;
            if (!iv.contains(kThreshold)) {
                ++signedOnly;
                fill(local, kSubDim, side(iv));
                continue;
            }
        }
        ++evaluated;
        // Within the sub-block, 2^3 cells get the same test: only those near a crossing are
        // evaluated, the others take their sign.
        // The cells' tests see the sub-block widened by a voxel; leaves whose field is 0 over
        // all of it are dropped once here rather than in each cell's interval, from the leaf
        // intervals of the test just done where there was one. A lone leaf is not 0 there: the
        // field reaches the threshold in the widened box.
        const FlatProgram tests = wide.size() == 1 ? wide
                                  : tested ? tree.prune(wide, widened, scratch.leafIntervals)
                                           : tree.prune(wide, widened, /*byInterval=*/true);
        const FlatProgram program4 = tree.prune(tests, box);
        for (int q = 0; q < 8; ++q) {
            const Coord cl = local.offsetBy((q & 1) ? 2 : 0, (q & 2) ? 2 : 0, (q & 4) ? 2 : 0);
            const Coord co = block.origin + cl;
            if (!sides.straddle(cl - around, cl.offsetBy(2))) {
                const Interval iv = tree.interval(
                    tests, voxelBox(co, 2, dx).expanded(widen));  // may reach outside box
                if (!iv.contains(kThreshold)) {
                    fill(cl, 2, side(iv));
                    continue;
                }
            }
            for (int m = 0; m < kCell; ++m) {
                const Coord c = co.offsetBy(m & 1, (m >> 1) & 1, m >> 2);
                scratch.points[m] = Vec3(c.x(), c.y(), c.z()) * dx;
            }
            primitives += tree.evaluate(program4, scratch.points.data(), kCell,
                                        scratch.values.data(), scratch.stack.data());
            voxels += kCell;
            for (int m = 0; m < kCell; ++m) {
                const Coord c = cl.offsetBy(m & 1, (m >> 1) & 1, m >> 2);
                const double f = scratch.values[m];
                out[LeafT::coordToOffset(c)] = T - float(f);
                sides.add(c, f);
                fmin = std::min(fmin, float(f));
                fmax = std::max(fmax, float(f));
            }
        }
    }
    counts.primitives += primitives;
    counts.voxels += voxels;
    counts.evaluated += evaluated;
    counts.signedOnly += signedOnly;
    counts.zero += zero;
}

}  // namespace

openvdb::FloatGrid::Ptr buildLevelSet(const Node& root, const LevelSetSettings& settings,
                                      LevelSetStats* stats) {
    const Box3 bounds = root.bounds();
    const Setup setup = setUp(bounds, settings);
    LevelSetStats local;
    LevelSetStats& st = stats ? *stats : local;
    st = LevelSetStats{};
    if (bounds.empty()) return finish(nullptr, setup);

    auto t = Clock::now();
    const FlatTree tree(root);
    std::vector<Block> blocks = FlatBlockFinder(tree, setup.dx, setup.margin, settings.interrupter)
                                    .find(setup.lo, setup.hi);
    st.findSeconds = secondsSince(t);
    size_t programBytes = 0;
    for (const Block& b : blocks)
        programBytes += sizeof(Block) + b.program.capacity() * sizeof(FlatOp);

    t = Clock::now();
    SampledBlocks sampled;
    sampled.leaves.resize(blocks.size());
    std::vector<std::pair<float, float>> ranges(blocks.size());
    SampleCounts counts;
    tbb::enumerable_thread_specific<Scratch> scratch;
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, blocks.size()), [&](const tbb::blocked_range<size_t>& r) {
            Scratch& s = scratch.local();
            for (size_t b = r.begin(); b != r.end(); ++b) {
                throwIfInterrupted(settings.interrupter);
                sampled.leaves[b] = std::make_unique<LeafT>(blocks[b].origin, 0.0f, true);
                float fmin = std::numeric_limits<float>::max(), fmax = -fmin;
                sampleBlock(tree, blocks[b], setup.dx, s, sampled.leaves[b]->buffer().data(), fmin,
                            fmax, counts);
                ranges[b] = {fmin, fmax};
            }
        });
    for (const auto& [fmin, fmax] : ranges)
        sampled.crossesThreshold =
            sampled.crossesThreshold || (fmin <= kThreshold && fmax >= kThreshold);
    st.sampleSeconds = secondsSince(t);
    st.leavesSampled = blocks.size();
    st.fieldEvaluations = counts.voxels;
    st.primitiveEvaluations = counts.primitives;
    st.subBlocksEvaluated = counts.evaluated;
    st.subBlocksSigned = counts.signedOnly;
    st.subBlocksZero = counts.zero;
    st.peakBytes = programBytes + blocks.size() * sizeof(LeafT);
    std::vector<Block>().swap(blocks);  // the programs are not needed past sampling
    if (!sampled.crossesThreshold) return finish(nullptr, setup);

    t = Clock::now();
    throwIfInterrupted(settings.interrupter);
    openvdb::FloatGrid::Ptr sdf = toLevelSet(sampled, setup.background, settings.halfWidthVoxels,
                                             setup.transform, &st.peakBytes, settings.interrupter);
    throwIfInterrupted(settings.interrupter);
    st.distanceSeconds = secondsSince(t);
    if (!sdf) return finish(nullptr, setup);
    st.activeVoxels = sdf->activeVoxelCount();

    if (settings.countLeastEvaluations) {
        t = Clock::now();
        std::atomic<uint64_t> least{0};
        openvdb::tree::LeafManager<const openvdb::FloatTree> leaves(sdf->tree());
        leaves.foreach ([&](const LeafT& leaf, size_t) {
            const FlatProgram program =
                tree.prune(tree.program(), voxelBox(leaf.origin(), kLeafDim, setup.dx));
            uint64_t n = 0;
            for (auto v = leaf.cbeginValueOn(); v; ++v) {
                const Coord c = v.getCoord();
                n += tree.leavesReaching(program, Vec3(c.x(), c.y(), c.z()) * setup.dx);
            }
            least += n;
        });
        st.leastPrimitiveEvaluations = least;
        st.countSeconds = secondsSince(t);
    }
    return finish(sdf, setup);
}

openvdb::FloatGrid::Ptr buildLevelSetReference(const Node& root, const LevelSetSettings& settings) {
    const Box3 bounds = root.bounds();
    const Setup setup = setUp(bounds, settings);
    if (bounds.empty()) return finish(nullptr, setup);
    const std::vector<Coord> origins =
        ReferenceBlockFinder(root, setup.dx, setup.margin).find(setup.lo, setup.hi);
    SampledBlocks sampled;
    sampled.leaves.resize(origins.size());
    std::vector<std::pair<float, float>> ranges(origins.size());
    tbb::parallel_for(size_t(0), origins.size(), [&](size_t b) {
        sampled.leaves[b] = std::make_unique<LeafT>(origins[b], 0.0f, true);
        float fmin = std::numeric_limits<float>::max(), fmax = -fmin;
        for (openvdb::Index n = 0; n < LeafT::SIZE; ++n) {
            const Coord c = origins[b] + LeafT::offsetToLocalCoord(n);
            const float f = static_cast<float>(root.value(Vec3(c.x(), c.y(), c.z()) * setup.dx));
            sampled.leaves[b]->setValueOnly(n, float(kThreshold) - f);
            fmin = std::min(fmin, f);
            fmax = std::max(fmax, f);
        }
        ranges[b] = {fmin, fmax};
    });
    for (const auto& [fmin, fmax] : ranges)
        sampled.crossesThreshold =
            sampled.crossesThreshold || (fmin <= kThreshold && fmax >= kThreshold);
    if (!sampled.crossesThreshold) return finish(nullptr, setup);
    return finish(
        toLevelSet(sampled, setup.background, settings.halfWidthVoxels, setup.transform, nullptr),
        setup);
}

float attributeShellVoxels(double adaptivity, int levels) {
    return levels == 0 && adaptivity <= 0.2 ? 2.0f : kWholeBand;
}

openvdb::MaskTree attributeShell(const openvdb::FloatGrid& surface, float shellVoxels) {
    openvdb::MaskTree shell(surface.tree(), false, openvdb::TopologyCopy());
    shell.voxelizeActiveTiles();
    if (shellVoxels == kWholeBand) return shell;
    const float limit = shellVoxels * static_cast<float>(surface.voxelSize()[0]);
    openvdb::tree::LeafManager<openvdb::MaskTree> leaves(shell);
    leaves.foreach ([&](openvdb::MaskTree::LeafNodeType& leaf, size_t) {
        const LeafT* values = surface.tree().probeConstLeaf(leaf.origin());
        for (Index n = 0; n < openvdb::MaskTree::LeafNodeType::SIZE; ++n) {
            if (!leaf.isValueOn(n)) continue;
            // A voxel of an active tile of `surface` has no leaf there: the tile's value.
            const float phi =
                values ? values->getValue(n) : surface.tree().getValue(leaf.offsetToGlobalCoord(n));
            if (!(std::abs(phi) < limit)) leaf.setValueOff(n);
        }
    });
    openvdb::tools::pruneInactive(shell);
    return shell;
}

MaterialGrids buildMaterialGrids(const Node& root, const openvdb::FloatGrid& surface,
                                 const openvdb::MaskTree& shell) {
    MotionPoses poses;
    poses.now = &root;
    return buildShellAttributes(poses, /*materials=*/true, surface, shell, shell).materials;
}

openvdb::Vec3SGrid::Ptr buildColorGrid(const Node& root, const openvdb::FloatGrid& surface,
                                       const openvdb::MaskTree& shell) {
    return buildMaterialGrids(root, surface, shell).color;
}

openvdb::Vec3SGrid::Ptr buildUvGrid(const Node& root, const openvdb::FloatGrid& surface,
                                    const openvdb::MaskTree& shell) {
    return attributeGrid(surface, shell, "uv", [&](size_t, Index, const Vec3& p) {
        const std::optional<Vec2> uv = root.uv(p);
        return uv ? openvdb::Vec3s(float(uv->x), float(uv->y), 1.0f) : openvdb::Vec3s(0.0f);
    });
}

double levelSetInsideVolume(const openvdb::FloatGrid& grid) {
    // The leaves' values straight from their buffers (a value iterator over every voxel took a
    // tenth of the check step), then the tiles above the leaves, each worth its voxel count.
    openvdb::tree::LeafManager<const openvdb::FloatTree> leaves(grid.tree());
    std::atomic<openvdb::Index64> inside{0};
    leaves.foreach ([&](const LeafT& leaf, size_t) {
        const float* v = leaf.buffer().data();
        openvdb::Index64 n = 0;
        for (Index i = 0; i < LeafT::SIZE; ++i) n += v[i] < 0.0f;
        inside += n;
    });
    auto tiles = grid.tree().cbeginValueAll();
    tiles.setMaxDepth(openvdb::FloatTree::ValueAllCIter::LEAF_DEPTH - 1);
    for (; tiles; ++tiles)
        if (*tiles < 0.0f) inside += tiles.getVoxelCount();
    const openvdb::Vec3d vs = grid.voxelSize();
    return double(inside) * vs.x() * vs.y() * vs.z();
}

}  // namespace blobflow
