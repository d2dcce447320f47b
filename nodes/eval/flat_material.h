// The material of a posed tree at many points through its flat form: each flat leaf's material
// (its outermost material node's, or its own), carried up the program by the operators' rules
// beside the field, so that a point needs one evaluation of a pruned program, not a walk of the
// whole tree.
#pragma once

#include "nodes/core/material.h"
#include "nodes/eval/flat_tree.h"

#include <optional>
#include <vector>

namespace blobflow {

/// The materials that one evaluation of a flat program carries (FlatTree::evaluate's hooks), by
/// the rules of Node::valueAndMaterial: a blend (sum, super_blend) weighs its children above 0 by
/// their fields (super_blend by its exponent's weights), a controlled blend its best clique's
/// members likewise, a union takes its strongest child's, an intersection its weakest's, a
/// difference A's; children that all carry one material give it unchanged (a uniform subtree's
/// material, exactly). The result equals materialAt up to the rounding of composed transform
/// matrices (a weight's last bits), where the field is above 0.
class FlatMaterialHooks final : public FlatHooks {
public:
    /// `fixed`: FlatMaterials::fixed(), one per leaf of `flat`.
    FlatMaterialHooks(const FlatTree& flat, const std::vector<std::optional<Material>>& fixed);
    /// Before each evaluation: the n points it evaluates (its buffers are kept from the last).
    void start(const Vec3* points, size_t n);

    void leaf(size_t row, uint32_t leaf, const double* values) override;
    void combine(const FlatOp& op, size_t row, size_t k, const double* children) override;

    /// The material at point i once the program has run (meaningful where its field is above 0).
    Material material(size_t i) const;

private:
    /// What a row holds: one material for all its points (`uniform`), the texture of one leaf's
    /// material node not read yet (`pending`: read only where a mix needs it, or at the end,
    /// once a point rather than once a leaf), or a material a point in mRows.
    struct RowState {
        const Material* uniform = nullptr;
        const FlatLeaf* pending = nullptr;
    };
    /// Row `row`'s materials written out a point (where values[i] is above 0).
    void materialize(size_t row, const double* values);
    Material texture(const FlatLeaf& leaf, size_t i) const;

    const FlatTree& mFlat;
    const std::vector<std::optional<Material>>& mFixed;
    const Vec3* mPoints = nullptr;
    size_t mN = 0;
    std::vector<Material> mRows;  ///< row r holds stack entry r's materials at the n points
    std::vector<RowState> mStates;
    std::vector<double> mWeights;
    std::vector<uint16_t> mMembers;
};

/// A posed tree's materials through its flat form, for many evaluations (one per leaf of a grid).
/// Keeps references to both: keep them alive.
class FlatMaterials {
public:
    /// `flat` is `root`'s flat form.
    FlatMaterials(const FlatTree& flat, const Node& root);

    /// Each flat leaf's material where it does not depend on the point (its material node's
    /// without a texture, or its node's uniformMaterial), else nullopt.
    const std::vector<std::optional<Material>>& fixed() const { return mFixed; }

    /// materialAt(root, points[i]) into out[i]: from `hooks` (which the evaluation of a program
    /// pruned to a box holding the points carried) where field[i] is above 0, from the tree where
    /// not.
    void finish(const FlatMaterialHooks& hooks, const Vec3* points, size_t n, const double* field,
                Material* out) const;

private:
    const Node& mRoot;
    std::vector<std::optional<Material>> mFixed;
};

}  // namespace blobflow
