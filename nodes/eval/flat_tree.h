// A posed BlobTree compiled into a flat form for fast sampling: a post-order program over the
// tree's leaves (primitives, or nodes it cannot look into), pruned per region so that a region
// evaluates only the leaves whose support reaches it (as libfive shortens its tape).
//
// Each node is compiled by its kind's FlatForm in the kind table (nodes/core/kinds.h): blend (sum),
// super_blend, union, intersection, difference, controlled_blend (max over its maximal cliques
// of the clique sums), transform (folded into each leaf's matrix), material and anchor (the
// child's field, unchanged). The kinds the table marks Opaque (warps, contact, bumps) are leaves
// evaluated through Node::value at the point its ancestors' transforms map to. A leaf's value is
// exactly what the tree computes, up to the rounding of composed transform matrices.
#pragma once

#include "nodes/core/node.h"

#include <cstdint>
#include <vector>

namespace blobflow {

/// One instruction of a flat program (post-order: a node's children come before it).
struct FlatOp {
    enum Kind : uint8_t {
        Leaf,          ///< push leaf `index`'s field
        Sum,           ///< pop `arity`, push their sum
        SuperBlend,    ///< pop `arity`, push SuperBlend::combine with exponent `index` of exponents
        Union,         ///< pop `arity`, push their max; max with 0 too when `clampAtZero`
        Intersection,  ///< pop `arity`, push max(0, min)
        Difference,    ///< pop 2 (A, B), push max(0, min(A, 2T - B)), 0 where A <= 0
        DifferenceNoB,  ///< pop 1 (A; B is 0 in the region), push max(0, min(A, 2T))
        /// pop `arity`, push the max over `index` cliques of the sum of their members (max with 0
        /// too when `clampAtZero`). The cliques follow it inline: each a Clique op, then its
        /// members as Member ops; they are data, skipped by the stack machine.
        ControlledBlend,
        Clique,  ///< one clique of the ControlledBlend before it: `arity` Member ops follow
        Member,  ///< a clique member: `index` is the child's position among the blend's children
    };
    Kind kind = Leaf;
    bool clampAtZero = false;
    uint16_t arity = 0;
    uint32_t index = 0;  ///< leaf index (Leaf) or exponent index (SuperBlend)
};

/// The op a node of an operator form compiles to (Sum, SuperBlend, Union, Intersection,
/// Difference, ControlledBlend); Leaf for the other forms (leaves, and the forms compiled away).
FlatOp::Kind flatOpOf(FlatForm form);

/// A program: the instructions of a (pruned) tree. Empty means the field is 0 in its region.
using FlatProgram = std::vector<FlatOp>;

/// A leaf of the flat tree: a node evaluated at localFromWorld * p.
struct FlatLeaf {
    const Node* node = nullptr;
    glm::dmat4 localFromWorld{1.0};
    bool identity = true;     ///< localFromWorld is the identity
    Box3 worldBounds;         ///< conservative box of the leaf's support, scene space
    bool nonNegative = true;  ///< its field is >= 0 everywhere (from its interval over its bounds)
    uint32_t primitives = 1;  ///< childless nodes under it (1 for a primitive): its cost weight
    /// The outermost material node above the leaf (its material is the leaf's, whatever lies
    /// below it), and the map from scene space into that node's space (where its texture is
    /// read); null where no material node is above it.
    const Node* materialNode = nullptr;
    glm::dmat4 materialFromWorld{1.0};
    bool materialIdentity = true;  ///< materialFromWorld is the identity
};

/// The child with the largest field (or, not `largest`, the smallest) of f[j * stride], j <
/// count, ties to the first: the child a union (an intersection) takes its attributes from.
inline size_t extremeChild(const double* f, size_t count, size_t stride, bool largest) {
    size_t pick = 0;
    for (size_t j = 1; j < count; ++j)
        if (largest ? f[j * stride] > f[pick * stride] : f[j * stride] < f[pick * stride]) pick = j;
    return pick;
}

/// What an evaluation carries beside the field (FlatTree::evaluate with hooks): a stack of its
/// own, row for row beside the fields' (row r holds stack entry r at the n points).
class FlatHooks {
public:
    virtual ~FlatHooks() = default;
    /// Leaf `leaf` was pushed as row `row`; `values`: its field at the n points.
    virtual void leaf(size_t row, uint32_t leaf, const double* values) = 0;
    /// Operator `op` is about to combine rows [row, row + k) into row `row`; `children`: their
    /// fields, child j's at point i at children[j * n + i]. `op` is an element of the program
    /// evaluated: a ControlledBlend's Clique and Member ops follow it.
    virtual void combine(const FlatOp& op, size_t row, size_t k, const double* children) = 0;
};

/// Two hooks in one evaluation, each told of every leaf and operator in turn.
class FlatHookPair final : public FlatHooks {
public:
    FlatHookPair(FlatHooks& first, FlatHooks& second) : mFirst(first), mSecond(second) {}
    void leaf(size_t row, uint32_t leaf, const double* values) override {
        mFirst.leaf(row, leaf, values);
        mSecond.leaf(row, leaf, values);
    }
    void combine(const FlatOp& op, size_t row, size_t k, const double* children) override {
        mFirst.combine(op, row, k, children);
        mSecond.combine(op, row, k, children);
    }

private:
    FlatHooks& mFirst;
    FlatHooks& mSecond;
};

/// A posed tree in flat form. Holds raw pointers into the tree: keep the tree alive.
class FlatTree {
public:
    /// Compiles the tree (recursion over children(), each node by its kind's flat form).
    /// The leaves point into the tree: it must outlive this flat form.
    explicit FlatTree(const Node& root);

    const FlatProgram& program() const { return mProgram; }
    const std::vector<FlatLeaf>& leaves() const { return mLeaves; }
    /// Largest stack depth any program pruned from program() needs.
    size_t maxStack() const { return mMaxStack; }
    /// The exponent of a SuperBlend op (its `index`).
    double exponent(uint32_t index) const { return mExponents[index]; }

    /// `program` restricted to the box (metres): leaves whose support misses it are dropped and
    /// operators simplified (a sum of one is that child; an intersection with a dropped child
    /// is 0; a difference without A is 0, without B is DifferenceNoB; a union that lost children
    /// is clamped at 0 unless its other children are non-negative; a controlled blend keeps the
    /// cliques with a member left, each without its dropped members, drops repeated ones and
    /// those inside another whose extra members are non-negative, and becomes a sum when one
    /// clique is left, clamped at 0 where a dropped clique's 0 could win). The result equals
    /// `program` at every point of the box. With `byInterval` a leaf is also dropped where its
    /// interval over the box is exactly [0, 0] (tighter than its bounds, at the cost of an
    /// interval).
    FlatProgram prune(const FlatProgram& program, const Box3& box, bool byInterval = false) const;
    /// prune(program, box, true) with the leaves' intervals over `box` already known: those that
    /// interval(program, box, &leafIntervals) gave, one per leaf of `program` in order.
    FlatProgram prune(const FlatProgram& program, const Box3& box,
                      const std::vector<Interval>& leafIntervals) const;

    /// Conservative range of the program's field over the box (metres). With `leafIntervals`,
    /// each leaf's interval too, in program order (for prune).
    Interval interval(const FlatProgram& program, const Box3& box,
                      std::vector<Interval>* leafIntervals = nullptr) const;

    /// Field of the program at n points (scene space), into out[0..n). `stack` is scratch of at
    /// least maxStack() * n doubles. Returns the number of leaf evaluations, each weighted by
    /// its `primitives` (a leaf is skipped, as 0, at points outside its worldBounds). With
    /// `hooks`, each leaf and operator is reported to them as it is evaluated.
    uint64_t evaluate(const FlatProgram& program, const Vec3* points, size_t n, double* out,
                      double* stack, FlatHooks* hooks = nullptr) const;

    /// Weighted number of leaves of `program` whose field is not 0 at p: the least number of
    /// primitive evaluations p needs.
    uint64_t leavesReaching(const FlatProgram& program, const Vec3& p) const;

private:
    /// Where a pruned child's code starts in the output, whether it is 0 in the region (no
    /// code), whether it is non-negative.
    struct PruneEntry {
        size_t start;
        bool zero;
        bool nonNegative;
    };

    /// Appends the node's code by its kind's FlatForm (nodes/core/kinds.h); returns the stack
    /// depth. `material`: the outermost material node above it and its map (null: none).
    struct MaterialAbove {
        const Node* node = nullptr;
        glm::dmat4 fromWorld{1.0};
        bool identity = true;
    };
    int compile(const Node& node, const glm::dmat4& localFromWorld, bool identity,
                const MaterialAbove& material);
    /// Appends one Leaf op evaluating the node as a whole.
    int compileLeaf(const Node& node, const glm::dmat4& localFromWorld, bool identity,
                    const MaterialAbove& material);
    /// prune's pass; `reaches(op, n)` decides whether leaf op, the n-th leaf of the program,
    /// stays.
    template <class Reaches>
    FlatProgram pruneWith(const FlatProgram& program, Reaches reaches) const;
    /// prune's step for any other operator `op`: its children's entries are on top of `stack`;
    /// they are replaced by the operator's own.
    void pruneOperator(const FlatOp& op, FlatProgram& out, std::vector<PruneEntry>& stack) const;
    /// prune's step for the ControlledBlend at program[pc]: its children's entries are on top of
    /// `stack`. Returns the index of its last clique op.
    size_t pruneControlledBlend(const FlatProgram& program, size_t pc, FlatProgram& out,
                                std::vector<PruneEntry>& stack) const;

    FlatProgram mProgram;
    std::vector<FlatLeaf> mLeaves;
    std::vector<double> mExponents;
    size_t mMaxStack = 1;
};

}  // namespace blobflow
