#include "nodes/eval/correspondence.h"

#include "nodes/operators/transform.h"

#include <glm/matrix.hpp>
#include "nodes/operators/warps.h"

#include <algorithm>
#include <array>
#include <optional>
#include <stdexcept>
#include <tuple>

namespace blobflow {

namespace {

/// The space map of a transform or warp node, from its parent's space to its child's and back;
/// null for every other node.
struct SpaceMapOf {
    const AffineTransform* affine = nullptr;
    const Warp* warp = nullptr;
    explicit SpaceMapOf(const Node& n) {
        switch (spaceMapOf(n.kind())) {
            case SpaceMap::Affine:
                affine = static_cast<const AffineTransform*>(&n);
                break;
            case SpaceMap::Warp:
                warp = static_cast<const Warp*>(&n);
                break;
            case SpaceMap::None:
                break;
        }
    }
    bool maps() const { return affine || warp; }
    Vec3 toChild(const Vec3& p) const {
        return affine ? Vec3(affine->localFromWorld() * glm::dvec4(p, 1.0)) : warp->inverse(p);
    }
    Vec3 fromChild(const Vec3& q) const { return affine ? affine->forward(q) : warp->forward(q); }
    const Node& child() const { return affine ? affine->child(0) : warp->child(0); }
};

/// `other`'s children paired with tree's in order by kind: the child of `other` that tree's
/// child i corresponds to, or null. Where both have the same kinds in the same order (nearly
/// always), child i is child i, without a list.
class ChildPairs {
public:
    ChildPairs() = default;
    ChildPairs(const Node& tree, const Node& other) : mOther(&other) {
        const size_t n = tree.childCount(), m = other.childCount();
        bool aligned = n == m;
        for (size_t i = 0; aligned && i < n; ++i)
            aligned = tree.child(i).kind() == other.child(i).kind();
        if (aligned) return;
        mPairs.assign(n, nullptr);
        for (size_t i = 0, j = 0; i < n && j < m; ++i) {
            size_t k = j;
            while (k < m && other.child(k).kind() != tree.child(i).kind()) ++k;
            if (k == m) continue;
            mPairs[i] = &other.child(k);
            j = k + 1;
        }
    }
    const Node* operator[](size_t i) const {
        if (!mOther) return nullptr;
        return mPairs.empty() ? &mOther->child(i) : mPairs[i];
    }

private:
    const Node* mOther = nullptr;
    std::vector<const Node*> mPairs;  ///< empty when aligned
};

/// How a node's correspondent comes from its children's: the mean of their displacements
/// weighted by their fields (blends), or the answer of the child whose field it takes.
enum class CarryRule { Mean, Largest, Smallest, Difference };

CarryRule carryRuleOf(FlatOp::Kind kind) {
    if (kind == FlatOp::Union) return CarryRule::Largest;
    if (kind == FlatOp::Intersection) return CarryRule::Smallest;
    if (kind == FlatOp::Difference || kind == FlatOp::DifferenceNoB) return CarryRule::Difference;
    return CarryRule::Mean;
}

/// The child a picking rule takes (FlatOp's formulas: a difference's A or B, whichever its
/// field takes, B only where B's field is above 0, for deep inside A, beyond B's support, the
/// clamp at 2T is not B's surface; ties to the first), from the children's fields
/// f[j * stride], j < count.
size_t pickedChild(CarryRule rule, const double* f, size_t count, size_t stride) {
    if (rule == CarryRule::Difference)
        return count == 2 && f[stride] > 0.0 && 2.0 * kThreshold - f[stride] < f[0] ? 1 : 0;
    return extremeChild(f, count, stride, rule == CarryRule::Largest);
}

template <size_t N>
using Targets = std::array<const Node*, N>;
template <size_t N>
using Points = std::array<Vec3, N>;

template <size_t N>
void carry(const Node& tree, const Targets<N>& others, const Vec3& p, Points<N>& out);

/// One target whose node is not of tree's kind: a map on either side that the other lacks is
/// the identity there; any other difference leaves the point where it is.
Vec3 carryDiverging(const Node& tree, const Node& other, const Vec3& p) {
    const SpaceMapOf a(tree), b(other);
    Points<1> r;
    if (a.maps()) {
        carry<1>(a.child(), {&other}, a.toChild(p), r);
        return r[0];
    }
    if (b.maps()) {
        carry<1>(tree, {&b.child()}, p, r);
        return b.fromChild(r[0]);
    }
    return p;
}

/// correspondingPoint into every non-null target at once: the tree's side (its maps, its
/// children's fields) is walked once for all of them.
template <size_t N>
void carry(const Node& tree, const Targets<N>& others, const Vec3& p, Points<N>& out) {
    Targets<N> same{};  // the targets of tree's kind, walked together below
    bool any = false;
    for (size_t k = 0; k < N; ++k) {
        if (!others[k]) continue;
        if (others[k] == &tree) {
            out[k] = p;  // the same subtree (a part that did not change)
        } else if (others[k]->kind() != tree.kind()) {
            out[k] = carryDiverging(tree, *others[k], p);
        } else {
            same[k] = others[k];
            any = true;
        }
    }
    if (!any) return;
    const SpaceMapOf a(tree);
    if (a.maps()) {
        Targets<N> kids{};
        for (size_t k = 0; k < N; ++k)
            if (same[k]) kids[k] = &SpaceMapOf(*same[k]).child();
        const Vec3 q = a.toChild(p);
        Points<N> r;
        carry<N>(a.child(), kids, q, r);
        // A child's point that stayed, under the same map, is p itself: exactly, not through
        // the rounding of the map and its inverse (a pose rebuilt with the same values is
        // another object, and its parts must not seem to move).
        std::optional<Vec3> here;
        for (size_t k = 0; k < N; ++k) {
            if (!same[k]) continue;
            const Vec3 there = SpaceMapOf(*same[k]).fromChild(r[k]);
            if (r[k] == q) {
                if (!here) here = a.fromChild(q);
                if (there == *here) {
                    out[k] = p;
                    continue;
                }
            }
            out[k] = there;
        }
        return;
    }
    const size_t count = tree.childCount();
    if (count == 0) {
        for (size_t k = 0; k < N; ++k)
            if (same[k]) out[k] = p;
        return;
    }
    if (count == 1) {  // its child's field, moved or not: the child's correspondent
        Targets<N> t{};
        for (size_t k = 0; k < N; ++k)
            if (same[k]) t[k] = ChildPairs(tree, *same[k])[0];
        Points<N> r;
        r.fill(p);
        carry<N>(tree.child(0), t, p, r);
        for (size_t k = 0; k < N; ++k)
            if (same[k]) out[k] = r[k];
        return;
    }
    // Children paired by kind, so that a part that comes or goes (tentacles withdrawn) leaves the
    // others paired; a child without a pair is its own correspondent.
    std::array<ChildPairs, N> pair;
    for (size_t k = 0; k < N; ++k)
        if (same[k]) pair[k] = ChildPairs(tree, *same[k]);
    const auto of = [&](size_t i, Points<N>& r) {
        Targets<N> t{};
        for (size_t k = 0; k < N; ++k) {
            r[k] = p;
            if (same[k]) t[k] = pair[k][i];
        }
        carry<N>(tree.child(i), t, p, r);
    };
    // A union's surface is its largest child's, an intersection's its smallest's, a difference's
    // A's or B's, whichever its field takes: that child's correspondent.
    const CarryRule rule = carryRuleOf(flatOpOf(flatFormOf(tree.kind())));
    double small[16];  // the children's fields; most nodes have few children
    std::vector<double> many(count > 16 ? count : 0);
    double* f = count > 16 ? many.data() : small;
    for (size_t i = 0; i < count; ++i) f[i] = tree.child(i).boundedValue(p);
    Points<N> r;
    if (rule != CarryRule::Mean) {
        of(pickedChild(rule, f, count, 1), r);
        for (size_t k = 0; k < N; ++k)
            if (same[k]) out[k] = r[k];
        return;
    }
    // The mean of the children's displacements (so that children that all stay give p exactly).
    Points<N> sum;
    sum.fill(Vec3(0.0));
    double total = 0.0;
    for (size_t i = 0; i < count; ++i) {
        if (!(f[i] > 0.0)) continue;
        of(i, r);
        for (size_t k = 0; k < N; ++k) sum[k] += f[i] * (r[k] - p);
        total += f[i];
    }
    if (!(total > 0.0)) of(0, r);  // outside every child: the first's
    for (size_t k = 0; k < N; ++k)
        if (same[k]) out[k] = total > 0.0 ? p + sum[k] / total : r[k];
}

/// Vec3(m * (p, 1)), as the flat tree maps a point into a leaf's space.
Vec3 applyMatrix(const glm::dmat4& m, const Vec3& p) { return Vec3(m * glm::dvec4(p, 1.0)); }

}  // namespace

struct FlatCorrespondence::LeafPair {
    /// The level the answer comes from: the leaf itself (correspondingPoint of the leaf's node
    /// into `other`), or an ancestor whose point is its own correspondent (no pair below it).
    bool atLeaf = false;
    const Node* other = nullptr;    ///< with atLeaf: the target's node the leaf pairs with
    glm::dmat4 fromWorld{1.0};      ///< without atLeaf: scene space to that ancestor's space
    bool identity = true;           ///< fromWorld is the identity
    std::vector<SpaceMapOf> chain;  ///< the target's maps above that level, outermost first
    /// Every map above is the same on both sides: an answer that stays is the point itself,
    /// exactly (as correspondingPoint keeps it).
    bool sameMaps = true;
};

namespace {

using LeafPair = FlatCorrespondence::LeafPair;

/// The pairing of a tree's flat leaves with a target, in the flat tree's order of leaves: the
/// walk of FlatTree's compile, taking each node with its target as correspondingPoint does.
class LeafPairing {
public:
    LeafPairing(const FlatTree& flat, std::vector<LeafPair>& out) : mFlat(flat), mOut(out) {}

    /// `other`: tree's node in the target (null: none); `own`: an ancestor's point is its own
    /// correspondent already, at `level`.
    void walk(const Node& tree, const Node* other, LeafPair level, bool own) {
        const FlatForm form = flatFormOf(tree.kind());
        if (!own && (!other || other == &tree)) own = true;
        if (!own && other->kind() != tree.kind() &&
            !(form == FlatForm::Primitive || form == FlatForm::Opaque)) {
            // A map on one side only is the identity on the other.
            const SpaceMapOf a(tree), b(*other);
            if (!a.maps() && b.maps()) {
                level.chain.push_back(b);
                level.sameMaps = false;
                walk(tree, &b.child(), std::move(level), false);
                return;
            }
            if (!a.maps()) own = true;
        }
        switch (form) {
            case FlatForm::Primitive:
            case FlatForm::Opaque: {
                const FlatLeaf& leaf = mFlat.leaves().at(mOut.size());
                if (leaf.node != &tree)
                    throw std::logic_error("correspondence: leaves out of order");
                if (!own) {
                    level.atLeaf = true;
                    level.other = other;
                }
                mOut.push_back(std::move(level));
                return;
            }
            case FlatForm::PassThrough:
                walk(tree.child(0), own ? nullptr : ChildPairs(tree, *other)[0], std::move(level),
                     own);
                return;
            case FlatForm::Transform: {
                const auto& t = static_cast<const AffineTransform&>(tree);
                const Node* next = nullptr;
                if (!own) {
                    level.fromWorld = glm::inverse(t.worldFromLocal()) * level.fromWorld;
                    level.identity = false;
                    if (other->kind() == tree.kind()) {
                        const auto& o = static_cast<const AffineTransform&>(*other);
                        level.chain.push_back(SpaceMapOf(o));
                        level.sameMaps = level.sameMaps && o.worldFromLocal() == t.worldFromLocal();
                        next = &o.child(0);
                    } else {
                        level.sameMaps = false;
                        next = other;
                    }
                }
                walk(t.child(0), next, std::move(level), own);
                return;
            }
            default: {  // an operator: its children paired by kind
                const ChildPairs pairs = own ? ChildPairs() : ChildPairs(tree, *other);
                for (size_t i = 0; i < tree.childCount(); ++i)
                    walk(tree.child(i), pairs[i], level, own);
            }
        }
    }

private:
    const FlatTree& mFlat;
    std::vector<LeafPair>& mOut;
};

/// The displacements (correspondent - point) of every target, row for row beside the fields of
/// a flat evaluation, carried by the operators' rules.
class CarryHooks final : public FlatHooks {
public:
    /// `rows`: buffers of the displacements' stacks, resized here (their values are written
    /// before they are read).
    CarryHooks(const FlatTree& flat, const std::vector<std::vector<LeafPair>>& pairs,
               const Vec3* points, size_t n, const uint8_t* wanted,
               std::vector<std::vector<Vec3>>& rows)
        : mFlat(flat), mPairs(pairs), mPoints(points), mN(n), mWanted(wanted), mRows(rows) {
        mRows.resize(pairs.size());
        for (std::vector<Vec3>& r : mRows) r.resize(std::max<size_t>(1, flat.maxStack()) * n);
    }

    void leaf(size_t row, uint32_t index, const double* values) override {
        const FlatLeaf& leaf = mFlat.leaves()[index];
        if (mPairs.size() == 2 && mPairs[0][index].atLeaf && mPairs[1][index].atLeaf) {
            bothAtLeaf(row, leaf, mPairs[0][index], mPairs[1][index], values);
            return;
        }
        for (size_t t = 0; t < mPairs.size(); ++t) {
            const LeafPair& pair = mPairs[t][index];
            Vec3* d = mRows[t].data() + row * mN;
            for (size_t i = 0; i < mN; ++i) {
                d[i] = Vec3(0.0);
                if (!(values[i] > 0.0)) continue;  // no weight in any blend above
                if (mWanted && !mWanted[i]) continue;
                const Vec3& p = mPoints[i];
                const Vec3 q = pair.atLeaf
                                   ? (leaf.identity ? p : applyMatrix(leaf.localFromWorld, p))
                                   : (pair.identity ? p : applyMatrix(pair.fromWorld, p));
                Vec3 a = pair.atLeaf ? correspondingPoint(*leaf.node, *pair.other, q) : q;
                if (pair.sameMaps && a == q) continue;  // it stayed: exactly p
                for (auto m = pair.chain.rbegin(); m != pair.chain.rend(); ++m) a = m->fromChild(a);
                d[i] = a - p;
            }
        }
    }

    void combine(const FlatOp& op, size_t row, size_t k, const double* f) override {
        const CarryRule rule = carryRuleOf(op.kind);
        for (std::vector<Vec3>& rows : mRows) {
            Vec3* d = rows.data() + row * mN;  // child j's displacement at i: d[j * mN + i]
            for (size_t i = 0; i < mN; ++i) {
                if (mWanted && !mWanted[i]) continue;
                if (rule != CarryRule::Mean) {
                    d[i] = d[pickedChild(rule, f + i, k, mN) * mN + i];
                    continue;
                }
                Vec3 sum(0.0);
                double total = 0.0;
                for (size_t j = 0; j < k; ++j) {
                    const double w = f[j * mN + i];
                    if (!(w > 0.0)) continue;
                    sum += w * d[j * mN + i];
                    total += w;
                }
                if (total > 0.0) d[i] = sum / total;  // else the first child's
            }
        }
    }

    /// leaf() for two targets that both pair with the leaf itself: the leaf's side walked once
    /// a point for both (correspondingPoints), the same answers.
    void bothAtLeaf(size_t row, const FlatLeaf& leaf, const LeafPair& first, const LeafPair& second,
                    const double* values) {
        Vec3* d0 = mRows[0].data() + row * mN;
        Vec3* d1 = mRows[1].data() + row * mN;
        const auto displacement = [](const LeafPair& pair, Vec3 a, const Vec3& q, const Vec3& p) {
            if (pair.sameMaps && a == q) return Vec3(0.0);  // it stayed: exactly p
            for (auto m = pair.chain.rbegin(); m != pair.chain.rend(); ++m) a = m->fromChild(a);
            return a - p;
        };
        for (size_t i = 0; i < mN; ++i) {
            d0[i] = d1[i] = Vec3(0.0);
            if (!(values[i] > 0.0)) continue;  // no weight in any blend above
            if (mWanted && !mWanted[i]) continue;
            const Vec3& p = mPoints[i];
            const Vec3 q = leaf.identity ? p : applyMatrix(leaf.localFromWorld, p);
            const auto [a0, a1] = correspondingPoints(*leaf.node, *first.other, *second.other, q);
            d0[i] = displacement(first, a0, q, p);
            d1[i] = displacement(second, a1, q, p);
        }
    }

    /// Target t's correspondent of point i, once the program has run.
    Vec3 answer(size_t t, size_t i) const { return mPoints[i] + mRows[t][i]; }

private:
    const FlatTree& mFlat;
    const std::vector<std::vector<LeafPair>>& mPairs;
    const Vec3* mPoints;
    size_t mN;
    const uint8_t* mWanted;  ///< null: every point
    std::vector<std::vector<Vec3>>& mRows;
};

}  // namespace

FlatCorrespondence::FlatCorrespondence(const FlatTree& flat, const Node& tree,
                                       std::vector<const Node*> targets)
    : mFlat(flat), mTree(tree), mTargets(targets), mPairs(targets.size()) {
    for (size_t t = 0; t < targets.size(); ++t) {
        LeafPairing(flat, mPairs[t]).walk(tree, targets[t], LeafPair{}, false);
        if (mPairs[t].size() != flat.leaves().size())
            throw std::logic_error("correspondence: the tree is not the flat tree's");
    }
}

FlatCorrespondence::~FlatCorrespondence() = default;

void FlatCorrespondence::evaluate(const FlatProgram& program, const Vec3* points, size_t n,
                                  double* field, std::vector<std::vector<Vec3>>& answers,
                                  const uint8_t* wanted, FlatHooks* also, Scratch* scratch) const {
    answers.resize(mPairs.size());
    for (auto& a : answers) a.resize(n);
    if (n == 0) return;
    Scratch local;
    Scratch& s = scratch ? *scratch : local;
    s.stack.resize(std::max<size_t>(1, mFlat.maxStack()) * n);
    CarryHooks hooks(mFlat, mPairs, points, n, wanted, s.rows);
    if (also) {
        FlatHookPair both(hooks, *also);
        mFlat.evaluate(program, points, n, field, s.stack.data(), &both);
    } else {
        mFlat.evaluate(program, points, n, field, s.stack.data(), &hooks);
    }
    for (size_t i = 0; i < n; ++i) {
        if (wanted && !wanted[i]) continue;
        // Where no leaf reaches, the tree's rule (each blend's first child's answer) decides.
        if (!(field[i] > 0.0)) {
            if (mTargets.size() == 2) {  // the tree's side walked once for both
                std::tie(answers[0][i], answers[1][i]) =
                    correspondingPoints(mTree, *mTargets[0], *mTargets[1], points[i]);
                continue;
            }
            for (size_t t = 0; t < mPairs.size(); ++t)
                answers[t][i] = correspondingPoint(mTree, *mTargets[t], points[i]);
            continue;
        }
        for (size_t t = 0; t < mPairs.size(); ++t) answers[t][i] = hooks.answer(t, i);
    }
}

Vec3 correspondingPoint(const Node& tree, const Node& other, const Vec3& p) {
    Points<1> out;
    carry<1>(tree, {&other}, p, out);
    return out[0];
}

std::pair<Vec3, Vec3> correspondingPoints(const Node& tree, const Node& first, const Node& second,
                                          const Vec3& p) {
    Points<2> out;
    carry<2>(tree, {&first, &second}, p, out);
    return {out[0], out[1]};
}

}  // namespace blobflow
