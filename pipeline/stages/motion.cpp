#include "pipeline/stages/motion.h"

#include "nodes/eval/correspondence.h"
#include "nodes/eval/flat_tree.h"
#include "pipeline/stages/attribute_grid.h"

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tree/LeafManager.h>

#include <algorithm>
#include <stdexcept>
#include <vector>

namespace blobflow {

namespace {

/// Box3 of a leaf's voxel centres, widened by `pad` metres.
Box3 leafBox(const openvdb::math::Transform& xf, const openvdb::CoordBBox& b, double pad) {
    const openvdb::Vec3d lo = xf.indexToWorld(b.min()), hi = xf.indexToWorld(b.max());
    return Box3{Vec3(lo.x(), lo.y(), lo.z()) - Vec3(pad), Vec3(hi.x(), hi.y(), hi.z()) + Vec3(pad)};
}

/// Newton steps that move a carried point onto the next pose's surface.
constexpr int kNewtonSteps = 2;

/// A flat tree's field at points, with the program pruned to a box around them.
struct FieldAt {
    const FlatTree& flat;
    std::vector<double> stack;
    void operator()(const Box3& box, const std::vector<Vec3>& points, std::vector<double>& out) {
        const FlatProgram program = flat.prune(flat.program(), box);
        out.resize(points.size());
        stack.resize(std::max<size_t>(1, flat.maxStack()) * points.size());
        if (!points.empty()) flat.evaluate(program, points.data(), points.size(), out.data(), stack.data());
    }
};

}  // namespace

openvdb::Vec3SGrid::Ptr buildVelocityGrid(const MotionPoses& poses,
                                          const openvdb::FloatGrid& surface,
                                          const openvdb::MaskTree& shell) {
    if (!poses.now || !poses.next)
        throw std::invalid_argument("velocity grid: both poses are needed");
    if (!(poses.dtSeconds > 0.0))
        throw std::invalid_argument("velocity grid: the time step must be > 0 seconds");
    const FlatTree now(*poses.now), next(*poses.next);
    const double voxel = surface.voxelSize()[0];
    const double e = 0.1 * voxel;                         // the gradient's step
    const double weakGradient = 1e-3 * kThreshold / voxel;  // below it, no Newton step
    const double maxStep = 2.0 * voxel;  // a Newton step's longest
    auto grid = attributeGrid(surface, shell, "vel", [](size_t, openvdb::Index, const Vec3&) {
        return openvdb::Vec3s(0.0f);
    });
    openvdb::tree::LeafManager<openvdb::Vec3STree> leaves(grid->tree());
    const openvdb::math::Transform& xf = surface.transform();
    leaves.foreach ([&](openvdb::Vec3STree::LeafNodeType& leaf, size_t) {
        std::vector<Vec3> points, carried, offset;
        std::vector<openvdb::Index> at;
        for (auto v = leaf.beginValueOn(); v; ++v) {
            const openvdb::Vec3d p = xf.indexToWorld(v.getCoord());
            points.emplace_back(p.x(), p.y(), p.z());
            carried.push_back(correspondingPoint(*poses.now, *poses.next, points.back()));
            at.push_back(v.pos());
        }
        const size_t n = points.size();
        FieldAt fieldNow{now, {}}, fieldNext{next, {}};
        std::vector<double> level, f;
        fieldNow(leafBox(xf, leaf.getNodeBoundingBox(), 0.0), points, level);
        // Newton steps onto next's iso-surface of each point's level: q, then q -+ e x_k.
        for (int iteration = 0; iteration < kNewtonSteps; ++iteration) {
            Box3 around;  // the points' box, for next's pruned program
            offset = carried;
            for (int k = 0; k < 3; ++k)
                for (double s : {-e, e})
                    for (const Vec3& q : carried) {
                        Vec3 o = q;
                        o[k] += s;
                        offset.push_back(o);
                        around.lo = glm::min(around.lo, o);
                        around.hi = glm::max(around.hi, o);
                    }
            fieldNext(around, offset, f);
            for (size_t i = 0; i < n; ++i) {
                Vec3 g;
                for (int k = 0; k < 3; ++k)
                    g[k] = (f[(2 * k + 2) * n + i] - f[(2 * k + 1) * n + i]) / (2.0 * e);
                const double gg = glm::dot(g, g);
                if (!(gg > weakGradient * weakGradient)) continue;
                Vec3 step = -(f[i] - level[i]) / gg * g;
                const double length = glm::length(step);
                if (length > maxStep) step *= maxStep / length;
                carried[i] += step;
            }
        }
        for (size_t i = 0; i < n; ++i) {
            const Vec3 v = (carried[i] - points[i]) / poses.dtSeconds;
            leaf.setValueOnly(at[i], openvdb::Vec3s(float(v.x), float(v.y), float(v.z)));
        }
    });
    grid->setVectorType(openvdb::VEC_CONTRAVARIANT_RELATIVE);  // a displacement per second
    return grid;
}

openvdb::Vec3SGrid::Ptr buildRestGrid(const Node& now, const Node& rest,
                                      const openvdb::FloatGrid& surface,
                                      const openvdb::MaskTree& shell) {
    auto grid = attributeGrid(surface, shell, "rest", [&](size_t, openvdb::Index, const Vec3& p) {
        const Vec3 r = correspondingPoint(now, rest, p);
        return openvdb::Vec3s(float(r.x), float(r.y), float(r.z));
    });
    grid->setVectorType(openvdb::VEC_CONTRAVARIANT_ABSOLUTE);  // positions
    return grid;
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
