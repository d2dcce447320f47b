// Where a point of a posed tree is in the same tree posed otherwise: the motion of the surface
// point (velocities) and its place on the unposed body (rest positions).
#pragma once

#include "nodes/core/node.h"
#include "nodes/eval/flat_tree.h"

#include <utility>
#include <vector>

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

/// correspondingPoint into several targets at many points, through the tree's flat form: each
/// flat leaf is paired once with its place in every target (the same pairing by kind, the same
/// maps on either side), so that a point needs one evaluation of a pruned program, not a walk of
/// the tree for each node's children's fields. Blends and operators carry as correspondingPoint
/// says; the answers are those of correspondingPoint up to the rounding of composed transform
/// matrices (where the field is not above 0, correspondingPoint's own). Keeps pointers into the
/// trees and the flat form: keep them alive.
class FlatCorrespondence {
public:
    /// `flat` is `tree`'s flat form; targets: the same tree in other poses.
    FlatCorrespondence(const FlatTree& flat, const Node& tree, std::vector<const Node*> targets);
    ~FlatCorrespondence();

    /// At the n points (scene space): the field of `program` (flat.program() or a pruning of
    /// it to a box holding the points) into field[0..n), and target t's correspondent of point
    /// i into answers[t][i] (resized to n). With `wanted`, only the points i where wanted[i] is
    /// set get answers (the others are left as they are); `also` rides on the same evaluation.
    /// `scratch`: buffers kept from one call to the next (one per thread), or null.
    struct Scratch {
        std::vector<double> stack;
        std::vector<std::vector<Vec3>> rows;
    };
    void evaluate(const FlatProgram& program, const Vec3* points, size_t n, double* field,
                  std::vector<std::vector<Vec3>>& answers, const uint8_t* wanted = nullptr,
                  FlatHooks* also = nullptr, Scratch* scratch = nullptr) const;

    /// A flat leaf's place in one target (built once per tree and target).
    struct LeafPair;

private:
    const FlatTree& mFlat;
    const Node& mTree;
    std::vector<const Node*> mTargets;
    std::vector<std::vector<LeafPair>> mPairs;  ///< per target, per flat leaf
};

}  // namespace blobflow
