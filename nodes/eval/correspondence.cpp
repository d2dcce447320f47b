#include "nodes/eval/correspondence.h"

#include "nodes/operators/transform.h"
#include "nodes/operators/warps.h"

#include <array>
#include <optional>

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
    // A's or B's, whichever its field takes (FlatOp's formulas): that child's correspondent.
    const FlatForm form = flatFormOf(tree.kind());
    double small[16];  // the children's fields; most nodes have few children
    std::vector<double> many(count > 16 ? count : 0);
    double* f = count > 16 ? many.data() : small;
    for (size_t i = 0; i < count; ++i) f[i] = tree.child(i).boundedValue(p);
    Points<N> r;
    if (form == FlatForm::Union || form == FlatForm::Intersection || form == FlatForm::Difference) {
        size_t pick = 0;
        if (form == FlatForm::Difference)
            pick = count == 2 && 2.0 * kThreshold - f[1] < f[0] ? 1 : 0;
        else
            for (size_t i = 1; i < count; ++i)
                if (form == FlatForm::Union ? f[i] > f[pick] : f[i] < f[pick]) pick = i;
        of(pick, r);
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

}  // namespace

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
