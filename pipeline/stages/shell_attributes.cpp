#include "pipeline/stages/shell_attributes.h"

#include "nodes/core/material.h"
#include "nodes/eval/correspondence.h"
#include "nodes/eval/flat_material.h"
#include "nodes/eval/flat_tree.h"
#include "pipeline/stages/attribute_grid.h"

#include <openvdb/tree/LeafManager.h>

#include <tbb/enumerable_thread_specific.h>

#include <cmath>
#include <optional>
#include <stdexcept>
#include <vector>

namespace blobflow {

namespace {

/// Newton steps that move a carried point onto the next pose's surface.
constexpr int kNewtonSteps = 2;

/// A field difference from a point's level below which the point is on the iso-surface: with a
/// gradient of at least weakGradient (1e-3 T a voxel), its Newton step would be under 1e-3 voxel.
constexpr double kOnSurface = 1e-6 * kThreshold;

/// The box of points[i] for i in `which`.
Box3 pointsBox(const std::vector<Vec3>& points, const std::vector<size_t>& which) {
    Box3 b;
    for (size_t i : which) b.extend(points[i]);
    return b;
}

/// points[i] for i in `which`, in that order.
std::vector<Vec3> gather(const std::vector<Vec3>& points, const std::vector<size_t>& which) {
    std::vector<Vec3> out;
    out.reserve(which.size());
    for (size_t i : which) out.push_back(points[i]);
    return out;
}

/// A flat tree's field at points, with the program pruned to a box around them.
struct FieldAt {
    const FlatTree& flat;
    std::vector<double> stack;
    void operator()(const Box3& box, const std::vector<Vec3>& points, std::vector<double>& out) {
        const FlatProgram program = flat.prune(flat.program(), box);
        out.resize(points.size());
        stack.resize(std::max<size_t>(1, flat.maxStack()) * points.size());
        if (!points.empty())
            flat.evaluate(program, points.data(), points.size(), out.data(), stack.data());
    }
};

/// Moves carried[i], for the points i in `moving`, onto next's iso-surface of level[i]: Newton
/// steps, f at q first; where q is not on it yet, f at q + e x_k too (a forward difference: a
/// step's gradient need not be exact). A point carried rigidly is already there and takes no
/// step.
void newtonSteps(const FlatTree& next, double voxel, const std::vector<double>& level,
                 std::vector<size_t> moving, std::vector<Vec3>& carried) {
    const double e = 0.1 * voxel;                           // the gradient's step
    const double weakGradient = 1e-3 * kThreshold / voxel;  // below it, no Newton step
    const double maxStep = 2.0 * voxel;                     // a Newton step's longest
    FieldAt fieldNext{next, {}};
    std::vector<double> f, g3;
    std::vector<Vec3> offset;
    for (int iteration = 0; iteration < kNewtonSteps && !moving.empty(); ++iteration) {
        fieldNext(pointsBox(carried, moving), gather(carried, moving), f);
        size_t kept = 0;
        for (size_t j = 0; j < moving.size(); ++j)
            if (!(std::abs(f[j] - level[moving[j]]) <= kOnSurface)) {
                moving[kept] = moving[j];
                f[kept++] = f[j];
            }
        moving.resize(kept);
        const size_t m = moving.size();
        if (m == 0) break;
        Box3 around;  // the offset points' box, for next's pruned program
        offset.clear();
        for (int k = 0; k < 3; ++k)
            for (size_t i : moving) {
                Vec3 o = carried[i];
                o[k] += e;
                offset.push_back(o);
                around.extend(o);
            }
        fieldNext(around, offset, g3);
        for (size_t j = 0; j < m; ++j) {
            const size_t i = moving[j];
            Vec3 g;
            for (int k = 0; k < 3; ++k) g[k] = (g3[k * m + j] - f[j]) / e;
            const double gg = glm::dot(g, g);
            if (!(gg > weakGradient * weakGradient)) continue;
            Vec3 step = -(f[j] - level[i]) / gg * g;
            const double length = glm::length(step);
            if (length > maxStep) step *= maxStep / length;
            carried[i] += step;
        }
    }
}

openvdb::Vec3s vec3s(const Vec3& v) { return openvdb::Vec3s(float(v.x), float(v.y), float(v.z)); }

}  // namespace

// (Over 60 lines: the pass's one loop over leaves, which fills four grids from one evaluation.)
ShellAttributes buildShellAttributes(const MotionPoses& poses, bool materials,
                                     const openvdb::FloatGrid& surface,
                                     const openvdb::MaskTree& shell,
                                     const openvdb::MaskTree& motionShell) {
    if (!poses.now) throw std::invalid_argument("motion grids: the frame's pose is needed");
    if (poses.next && !(poses.dtSeconds > 0.0))
        throw std::invalid_argument("motion grids: the time step must be > 0 seconds");
    ShellAttributes out;
    MaterialGrids& mat = out.materials;
    MotionGrids& motion = out.motion;
    if (materials) {
        mat.color = emptyAttributeGrid(surface, shell, "Cd");
        mat.roughness = emptyAttributeGrid<openvdb::FloatGrid>(
            surface, shell, "roughness", static_cast<float>(kDefaultMaterial.roughness));
    }
    if (poses.next) motion.velocity = emptyAttributeGrid(surface, motionShell, "vel");
    if (poses.rest) motion.rest = emptyAttributeGrid(surface, motionShell, "rest");
    const bool moves = motion.velocity || motion.rest;
    if (!materials && !moves) return out;

    const FlatTree now(*poses.now);
    const std::optional<FlatTree> next =
        poses.next ? std::optional<FlatTree>(std::in_place, *poses.next) : std::nullopt;
    std::vector<const Node*> targets;  // next first, then rest
    if (poses.next) targets.push_back(poses.next);
    if (poses.rest) targets.push_back(poses.rest);
    const FlatCorrespondence carry(now, *poses.now, targets);
    const FlatMaterials flatMaterials(now, *poses.now);
    const double voxel = surface.voxelSize()[0];
    const openvdb::math::Transform& xf = surface.transform();
    // The leaves of the shell the pass walks: all of `shell` for the materials, else the
    // motion's.
    openvdb::tree::LeafManager<const openvdb::MaskTree> leaves(materials ? shell : motionShell);
    // Buffers each thread keeps from one leaf to the next.
    struct Scratch {
        FlatCorrespondence::Scratch carry;
        std::optional<FlatMaterialHooks> hooks;
    };
    tbb::enumerable_thread_specific<Scratch> scratch;
    leaves.foreach ([&](const openvdb::MaskTree::LeafNodeType& leaf, size_t) {
        Scratch& own = scratch.local();
        const auto [points, at] = leafVoxels(leaf, xf);
        const size_t n = points.size();
        const openvdb::Coord origin = leaf.origin();
        // Which voxels the motion grids hold (all of them where the pass walks their shell).
        const openvdb::MaskTree::LeafNodeType* motionLeaf =
            moves ? motionShell.probeConstLeaf(origin) : nullptr;
        std::vector<uint8_t> wanted(n, 0);
        std::vector<size_t> moving;
        for (size_t i = 0; i < n; ++i)
            if (motionLeaf && motionLeaf->isValueOn(at[i])) {
                wanted[i] = 1;
                moving.push_back(i);
            }
        // The field at the points (their levels), their materials and their correspondents, in
        // one evaluation of the program pruned to the leaf.
        const FlatProgram program =
            now.prune(now.program(), leafWorldBox(xf, leaf.getNodeBoundingBox()));
        std::vector<double> level(n);
        std::vector<std::vector<Vec3>> answers;
        FlatMaterialHooks* hooks = nullptr;
        if (materials) {
            if (!own.hooks) own.hooks.emplace(now, flatMaterials.fixed());
            hooks = &*own.hooks;
            hooks->start(points.data(), n);
        }
        if (!moving.empty()) {
            carry.evaluate(program, points.data(), n, level.data(), answers, wanted.data(), hooks,
                           &own.carry);
        } else if (n > 0) {
            own.carry.stack.resize(std::max<size_t>(1, now.maxStack()) * n);
            now.evaluate(program, points.data(), n, level.data(), own.carry.stack.data(), hooks);
        }
        if (hooks) {
            std::vector<Material> m(n);
            flatMaterials.finish(*hooks, points.data(), n, level.data(), m.data());
            auto* color = mat.color->tree().probeLeaf(origin);
            auto* roughness = mat.roughness->tree().probeLeaf(origin);
            for (size_t i = 0; i < n; ++i) {
                color->setValueOnly(at[i], vec3s(m[i].baseColor));
                roughness->setValueOnly(at[i], static_cast<float>(m[i].roughness));
            }
        }
        if (moving.empty()) return;
        if (motion.rest) {
            auto* rest = motion.rest->tree().probeLeaf(origin);
            for (size_t i : moving) rest->setValueOnly(at[i], vec3s(answers.back()[i]));
        }
        if (!next) return;
        std::vector<Vec3>& carried = answers.front();
        newtonSteps(*next, voxel, level, moving, carried);
        auto* velocity = motion.velocity->tree().probeLeaf(origin);
        for (size_t i : moving)
            velocity->setValueOnly(at[i], vec3s((carried[i] - points[i]) / poses.dtSeconds));
    });
    if (motion.velocity) motion.velocity->setVectorType(openvdb::VEC_CONTRAVARIANT_RELATIVE);
    if (motion.rest) motion.rest->setVectorType(openvdb::VEC_CONTRAVARIANT_ABSOLUTE);  // positions
    return out;
}

}  // namespace blobflow
