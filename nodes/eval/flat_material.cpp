#include "nodes/eval/flat_material.h"

#include "nodes/operators/blends.h"
#include "nodes/operators/operator_math.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace blobflow {

namespace {

Vec3 applyPoint(const glm::dmat4& m, const Vec3& p) { return Vec3(m * glm::dvec4(p, 1.0)); }

bool sameMaterial(const Material& a, const Material& b) {
    return a.baseColor == b.baseColor && a.roughness == b.roughness;
}

/// The child a picking op takes at a point (Union: the strongest, Intersection: the weakest,
/// ties to the first; a difference: A), from the children's fields f[j * stride], j < count.
size_t pickedMaterialChild(FlatOp::Kind kind, const double* f, size_t count, size_t stride) {
    if (kind != FlatOp::Union && kind != FlatOp::Intersection) return 0;
    return extremeChild(f, count, stride, kind == FlatOp::Union);
}

}  // namespace

FlatMaterialHooks::FlatMaterialHooks(const FlatTree& flat,
                                     const std::vector<std::optional<Material>>& fixed)
    : mFlat(flat), mFixed(fixed), mStates(std::max<size_t>(1, flat.maxStack())) {}

void FlatMaterialHooks::start(const Vec3* points, size_t n) {
    mPoints = points;
    mN = n;
    mRows.resize(std::max<size_t>(1, mFlat.maxStack()) * n);  // each row written before it is read
    std::fill(mStates.begin(), mStates.end(), RowState{});
}

Material FlatMaterialHooks::texture(const FlatLeaf& leaf, size_t i) const {
    const Vec3& p = mPoints[i];
    return leaf.materialNode->material(
        leaf.materialIdentity ? p : applyPoint(leaf.materialFromWorld, p));
}

void FlatMaterialHooks::leaf(size_t row, uint32_t index, const double* values) {
    const FlatLeaf& leaf = mFlat.leaves()[index];
    RowState& state = mStates[row];
    state = RowState{};
    if (const std::optional<Material>& fixed = mFixed[index]) {
        state.uniform = &*fixed;
        return;
    }
    if (leaf.materialNode) {
        state.pending = &leaf;
        return;
    }
    // A node whose material varies below it (a warp over textured parts): its own walk.
    Material* m = mRows.data() + row * mN;
    for (size_t i = 0; i < mN; ++i) {
        m[i] = kDefaultMaterial;  // where the value is not above 0, no operator above weighs it
        const Vec3& p = mPoints[i];
        if (values[i] > 0.0)
            leaf.node->valueAndMaterial(leaf.identity ? p : applyPoint(leaf.localFromWorld, p),
                                        m[i]);
    }
}

void FlatMaterialHooks::materialize(size_t row, const double* values) {
    RowState& state = mStates[row];
    Material* m = mRows.data() + row * mN;
    if (state.uniform) std::fill(m, m + mN, *state.uniform);
    if (state.pending)
        for (size_t i = 0; i < mN; ++i)
            m[i] = values[i] > 0.0 ? texture(*state.pending, i) : kDefaultMaterial;
    state = RowState{};
}

// (Over 60 lines: the rows that need no work a point first, then one case per rule, as
// FlatTree::evaluate's loop; the weights of each mixing op are made in place.)
void FlatMaterialHooks::combine(const FlatOp& op, size_t row, size_t k, const double* f) {
    // Children that all carry one material (or one texture not read yet) give it unchanged.
    const RowState first = mStates[row];
    bool same = first.uniform || first.pending;
    for (size_t j = 1; same && j < k; ++j) {
        const RowState& s = mStates[row + j];
        same = first.uniform
                   ? s.uniform && sameMaterial(*s.uniform, *first.uniform)
                   : s.pending && s.pending->materialNode == first.pending->materialNode &&
                         s.pending->materialFromWorld == first.pending->materialFromWorld;
    }
    if (same) return;  // mStates[row] is already the result
    for (size_t j = 0; j < k; ++j) materialize(row + j, f + j * mN);
    Material* m = mRows.data() + row * mN;  // child j's material at point i: m[j * mN + i]
    const bool mixes = op.kind == FlatOp::Sum || op.kind == FlatOp::SuperBlend ||
                       op.kind == FlatOp::ControlledBlend;
    if (!mixes) {
        for (size_t i = 0; i < mN; ++i)
            m[i] = m[pickedMaterialChild(op.kind, f + i, k, mN) * mN + i];
        return;
    }
    mWeights.resize(k);
    for (size_t i = 0; i < mN; ++i) {
        // The children that weigh, and their weights.
        if (op.kind == FlatOp::ControlledBlend) {
            mMembers.clear();
            double bestSum = -std::numeric_limits<double>::infinity();
            const FlatOp* q = &op + 1;  // the cliques follow the op
            for (uint32_t c = 0; c < op.index; ++c) {
                const size_t size = q->arity;
                double sum = 0.0;
                for (size_t a = 1; a <= size; ++a) sum = opmath::sum(sum, f[q[a].index * mN + i]);
                if (sum > bestSum) {
                    bestSum = sum;
                    mMembers.clear();
                    for (size_t a = 1; a <= size; ++a) mMembers.push_back(uint16_t(q[a].index));
                }
                q += size + 1;
            }
            std::fill(mWeights.begin(), mWeights.end(), 0.0);
            for (uint16_t j : mMembers) mWeights[j] = std::max(0.0, f[j * mN + i]);
        } else if (op.kind == FlatOp::SuperBlend) {
            const double e = mFlat.exponent(op.index);
            double top = 0.0;
            for (size_t j = 0; j < k; ++j) top = std::max(top, f[j * mN + i]);
            for (size_t j = 0; j < k; ++j)
                mWeights[j] = SuperBlend::materialWeight(f[j * mN + i], top, e);
        } else {
            for (size_t j = 0; j < k; ++j) mWeights[j] = std::max(0.0, f[j * mN + i]);
        }
        // The children that weigh: one material among them passes unchanged, else their mean.
        size_t first = k;
        bool uniform = true;
        for (size_t j = 0; j < k; ++j) {
            if (!(f[j * mN + i] > 0.0 && mWeights[j] > 0.0)) continue;
            if (first == k)
                first = j;
            else if (!sameMaterial(m[j * mN + i], m[first * mN + i]))
                uniform = false;
        }
        if (first == k) continue;  // nothing weighs: the op's field is not above 0 here
        if (uniform) {
            m[i] = m[first * mN + i];
            continue;
        }
        MaterialMix mix;
        for (size_t j = 0; j < k; ++j)
            if (f[j * mN + i] > 0.0 && mWeights[j] > 0.0) mix.add(m[j * mN + i], mWeights[j]);
        m[i] = mix.mean();
    }
}

FlatMaterials::FlatMaterials(const FlatTree& flat, const Node& root) : mRoot(root) {
    for (const FlatLeaf& leaf : flat.leaves()) {
        const Node& decides = leaf.materialNode ? *leaf.materialNode : *leaf.node;
        mFixed.push_back(decides.uniformMaterial());
    }
}

Material FlatMaterialHooks::material(size_t i) const {
    const RowState& state = mStates[0];
    if (state.uniform) return *state.uniform;
    if (state.pending) return texture(*state.pending, i);
    return mRows[i];
}

void FlatMaterials::finish(const FlatMaterialHooks& hooks, const Vec3* points, size_t n,
                           const double* field, Material* out) const {
    for (size_t i = 0; i < n; ++i)
        out[i] = field[i] > 0.0 ? hooks.material(i) : materialAt(mRoot, points[i]);
}

}  // namespace blobflow
