// Where a point of a posed tree is in the same tree posed otherwise: the motion of the surface
// point (velocities) and its place on the unposed body (rest positions).
#pragma once

#include "nodes/core/node.h"

#include <utility>

namespace blobflow {

/// The point of `other` (the same tree in another pose: another time, or the rest pose) that the
/// point p of `tree` corresponds to, both in scene space (metres). Each transform and warp of
/// `tree` maps p into its child's space and the matching node of `other` maps the result back
/// out: a point carried by a primitive's frame follows that frame. A blend gives the mean of its
/// children's answers weighted by their fields at p (their contributions, as materials blend;
/// where no child's field is above 0, the first child's); a union, intersection or difference the
/// answer of the child whose field it takes at p. Where the two
/// trees differ in structure, a transform or warp present in one only is taken as the identity
/// in the other, children are paired in order by kind (a child that comes or goes leaves the
/// others paired), and below any other difference (another kind, a child without a pair) the
/// point is its own correspondent. So a tree corresponds to itself at every point exactly, and
/// rigid motions of a subtree are followed exactly.
Vec3 correspondingPoint(const Node& tree, const Node& other, const Vec3& p);

/// correspondingPoint into two trees at once (the next frame's pose and the rest pose): the
/// same answers, the tree's side walked once.
std::pair<Vec3, Vec3> correspondingPoints(const Node& tree, const Node& first, const Node& second,
                                          const Vec3& p);

}  // namespace blobflow
