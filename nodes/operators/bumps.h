// Bump detail made of real geometry: a seeded distribution of small spheres tangent to a
// surface (the starfish's skin, after the paper's section 2.4).
#pragma once

#include "nodes/core/node.h"

#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

namespace blobflow {

/// Settings of the bump distribution.
struct BumpSettings {
    uint64_t seed = 1;     ///< the same seed gives the same bumps
    int count = 100;       ///< number of spheres, >= 1
    double radius = 0.02;  ///< sphere radius, metres, > 0
    bool blend = false;    ///< blend the spheres into the surface (else CSG union)
};

/// Moves p onto n's surface (value T) by Newton's method along the gradient; false if it does
/// not converge (p is then left where the steps took it).
bool projectOntoSurface(const Node& n, Vec3& p);

/// A surface with bumps: `count` spheres of `radius`, each touching the child's surface from
/// outside at a point found by projecting seeded random points of the child's bounds onto the
/// surface (Newton steps along the gradient). Spheres are point primitives with a radius of
/// influence of 2 * radius, found through a uniform grid so that a query evaluates only the
/// few that reach it. Place a bumps node below a subtree's transforms: the bumps then ride the
/// surface from frame to frame.
class BumpSpheres final : public Node {
public:
    /// @throw ValueError for a count or radius outside its parameter's range, or a child with no
    ///        surface to put bumps on.
    BumpSpheres(NodePtr child, BumpSettings settings);

    double value(const Vec3& p) const override;
    Vec3 gradient(const Vec3& p) const override;
    Box3 bounds() const override;
    Interval interval(const Box3& b) const override;
    Material material(const Vec3& p) const override;  ///< the child's
    NodeKind kind() const override { return NodeKind::Bumps; }
    BLOBFLOW_ONE_CHILD(mChild)

    /// Centres of the spheres, in placement order.
    const std::vector<Vec3>& centres() const { return mCentres; }
    /// Where each sphere touches the surface.
    const std::vector<Vec3>& contacts() const { return mContacts; }

private:
    /// Field of sphere i at p, and its gradient.
    double sphereValue(size_t i, const Vec3& p) const;
    /// Indices of the spheres whose support may reach p.
    const std::vector<uint32_t>* cellOf(const Vec3& p) const;
    int64_t key(int64_t x, int64_t y, int64_t z) const;

    NodePtr mChild;
    BumpSettings mSettings;
    std::vector<Vec3> mCentres, mContacts;
    double mCell;  ///< grid cell size, metres: the spheres' support radius
    std::unordered_map<int64_t, std::vector<uint32_t>> mGrid;
    Box3 mBumpBounds;
    /// For interval(): the spheres ordered along the axis their centres spread most on
    /// (mSortAxis), as (coordinate, index), so a box finds the few near it by bisection.
    int mSortAxis = 0;
    std::vector<std::pair<double, uint32_t>> mSorted;
};

class NodeRegistry;
/// Adds this family's node types (bumps) to the registry (nodes/operators/builtin_nodes.h).
void registerBumpNodes(NodeRegistry& registry);

}  // namespace blobflow
