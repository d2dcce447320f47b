#include "pipeline/stages/motion.h"

#include "nodes/eval/correspondence.h"
#include "nodes/eval/flat_tree.h"
#include "pipeline/stages/attribute_grid.h"

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tree/LeafManager.h>

#include <algorithm>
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

}  // namespace

MotionGrids buildMotionGrids(const MotionPoses& poses, const openvdb::FloatGrid& surface,
                             const openvdb::MaskTree& shell) {
    if (!poses.now) throw std::invalid_argument("motion grids: the frame's pose is needed");
    if (poses.next && !(poses.dtSeconds > 0.0))
        throw std::invalid_argument("motion grids: the time step must be > 0 seconds");
    MotionGrids out;
    if (poses.next) out.velocity = emptyAttributeGrid(surface, shell, "vel");
    if (poses.rest) out.rest = emptyAttributeGrid(surface, shell, "rest");
    if (!out.velocity && !out.rest) return out;
    const FlatTree now(*poses.now);
    const std::optional<FlatTree> next =
        poses.next ? std::optional<FlatTree>(std::in_place, *poses.next) : std::nullopt;
    std::vector<const Node*> targets;  // next first, then rest
    if (poses.next) targets.push_back(poses.next);
    if (poses.rest) targets.push_back(poses.rest);
    const FlatCorrespondence carry(now, *poses.now, targets);
    const double voxel = surface.voxelSize()[0];
    const double e = 0.1 * voxel;                           // the gradient's step
    const double weakGradient = 1e-3 * kThreshold / voxel;  // below it, no Newton step
    const double maxStep = 2.0 * voxel;                     // a Newton step's longest
    // The grids share the shell's topology: their leaves come in one order.
    using LeafManager = openvdb::tree::LeafManager<openvdb::Vec3STree>;
    std::optional<LeafManager> velLeaves, restLeaves;
    if (out.velocity) velLeaves.emplace(out.velocity->tree());
    if (out.rest) restLeaves.emplace(out.rest->tree());
    LeafManager& leaves = velLeaves ? *velLeaves : *restLeaves;
    const openvdb::math::Transform& xf = surface.transform();
    leaves.foreach ([&](openvdb::Vec3STree::LeafNodeType& leaf, size_t index) {
        const auto [points, at] = leafVoxels(leaf, xf);
        std::vector<Vec3> carried, offset;
        const size_t n = points.size();
        // The frame's field at the points (their levels) and their correspondents, in one
        // evaluation of the program pruned to the leaf.
        std::vector<double> level(n);
        std::vector<std::vector<Vec3>> answers;
        carry.evaluate(now.prune(now.program(), leafWorldBox(xf, leaf.getNodeBoundingBox())),
                       points.data(), n, level.data(), answers);
        if (restLeaves)
            for (size_t i = 0; i < n; ++i) {
                const Vec3& r = answers.back()[i];
                restLeaves->leaf(index).setValueOnly(
                    at[i], openvdb::Vec3s(float(r.x), float(r.y), float(r.z)));
            }
        if (!next) return;
        carried = std::move(answers.front());
        FieldAt fieldNext{*next, {}};
        std::vector<double> f;
        // Newton steps onto next's iso-surface of each point's level: f at q first; where q is
        // not on it yet, f at q + e x_k too (a forward difference: a step's gradient need not be
        // exact). A point carried rigidly is already there and takes no step.
        std::vector<size_t> moving(n);
        for (size_t i = 0; i < n; ++i) moving[i] = i;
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
            std::vector<double> g3;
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
        for (size_t i = 0; i < n; ++i) {
            const Vec3 v = (carried[i] - points[i]) / poses.dtSeconds;
            velLeaves->leaf(index).setValueOnly(at[i],
                                                openvdb::Vec3s(float(v.x), float(v.y), float(v.z)));
        }
    });
    if (out.velocity) out.velocity->setVectorType(openvdb::VEC_CONTRAVARIANT_RELATIVE);
    if (out.rest) out.rest->setVectorType(openvdb::VEC_CONTRAVARIANT_ABSOLUTE);  // positions
    return out;
}

AdvectionResidual advectionResidual(const Mesh& mesh, const openvdb::FloatGrid& next,
                                    double dtSeconds, double movingVoxels) {
    if (mesh.velocities.size() != mesh.positions.size() ||
        mesh.normals.size() != mesh.positions.size())
        throw std::invalid_argument(
            "advection residual: the mesh needs one velocity and one normal per vertex");
    if (!(dtSeconds > 0.0)) throw std::invalid_argument("advection residual: dt must be > 0");
    const double voxel = next.voxelSize()[0];
    openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> phi(next);
    const auto distance = [&](const glm::dvec3& p) {
        return std::abs(double(phi.wsSample(openvdb::Vec3d(p.x, p.y, p.z)))) / voxel;
    };
    AdvectionResidual r;
    r.vertices = mesh.positions.size();
    for (size_t i = 0; i < r.vertices; ++i) {
        const glm::dvec3 p(mesh.positions[i]), step = glm::dvec3(mesh.velocities[i]) * dtSeconds;
        // Motion along the surface leaves the distance as it is: the normal part decides.
        if (std::abs(glm::dot(step, glm::dvec3(mesh.normals[i]))) < movingVoxels * voxel) continue;
        ++r.moving;
        r.stillVoxels += distance(p);
        r.advectedVoxels += distance(p + step);
    }
    if (r.moving > 0) {
        r.stillVoxels /= double(r.moving);
        r.advectedVoxels /= double(r.moving);
    }
    return r;
}

}  // namespace blobflow
