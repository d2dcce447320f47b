#include "nodes/eval/correspondence.h"

#include "nodes/operators/transform.h"
#include "nodes/operators/warps.h"

namespace blobflow {

namespace {

/// The space map of a transform or warp node, from its parent's space to its child's and back;
/// null for every other node.
struct SpaceMapOf {
    const AffineTransform* affine = nullptr;
    const Warp* warp = nullptr;
    explicit SpaceMapOf(const Node& n) {
        switch (spaceMapOf(n.kind())) {
        case SpaceMap::Affine: affine = static_cast<const AffineTransform*>(&n); break;
        case SpaceMap::Warp: warp = static_cast<const Warp*>(&n); break;
        case SpaceMap::None: break;
        }
    }
    bool maps() const { return affine || warp; }
    Vec3 toChild(const Vec3& p) const {
        return affine ? Vec3(affine->localFromWorld() * glm::dvec4(p, 1.0)) : warp->inverse(p);
    }
    Vec3 fromChild(const Vec3& q) const { return affine ? affine->forward(q) : warp->forward(q); }
    const Node& child(const Node& n) const { return *n.children()[0]; }
};

}  // namespace

Vec3 correspondingPoint(const Node& tree, const Node& other, const Vec3& p) {
    if (&tree == &other) return p;  // the same subtree (a part that did not change)
    const SpaceMapOf a(tree), b(other);
    if (a.maps() && b.maps() && tree.kind() == other.kind())
        return b.fromChild(correspondingPoint(a.child(tree), b.child(other), a.toChild(p)));
    if (a.maps() && tree.kind() != other.kind())  // a map that `other` lacks: its identity there
        return correspondingPoint(a.child(tree), other, a.toChild(p));
    if (b.maps() && tree.kind() != other.kind())  // a map that `tree` lacks
        return b.fromChild(correspondingPoint(tree, b.child(other), p));
    if (tree.kind() != other.kind()) return p;
    const std::vector<NodePtr> kids = tree.children(), otherKids = other.children();
    if (kids.empty()) return p;
    if (kids.size() == 1 && otherKids.size() == 1)
        return correspondingPoint(*kids[0], *otherKids[0], p);
    // Children paired in order by kind, so that a part that comes or goes (tentacles withdrawn)
    // leaves the others paired; a child without a pair is its own correspondent.
    std::vector<const Node*> pair(kids.size(), nullptr);
    for (size_t i = 0, j = 0; i < kids.size() && j < otherKids.size(); ++i) {
        size_t k = j;
        while (k < otherKids.size() && otherKids[k]->kind() != kids[i]->kind()) ++k;
        if (k == otherKids.size()) continue;
        pair[i] = otherKids[k].get();
        j = k + 1;
    }
    const auto of = [&](size_t i) {
        return pair[i] ? correspondingPoint(*kids[i], *pair[i], p) : p;
    };
    // A union's surface is its largest child's, an intersection's its smallest's, a difference's
    // A's or B's, whichever its field takes (FlatOp's formulas): that child's correspondent.
    const FlatForm form = flatFormOf(tree.kind());
    if (form == FlatForm::Union || form == FlatForm::Intersection || form == FlatForm::Difference) {
        std::vector<double> f(kids.size());
        for (size_t i = 0; i < kids.size(); ++i) f[i] = kids[i]->boundedValue(p);
        size_t pick = 0;
        if (form == FlatForm::Difference)
            pick = kids.size() == 2 && 2.0 * kThreshold - f[1] < f[0] ? 1 : 0;
        else
            for (size_t i = 1; i < kids.size(); ++i)
                if (form == FlatForm::Union ? f[i] > f[pick] : f[i] < f[pick]) pick = i;
        return of(pick);
    }
    Vec3 sum(0.0);
    double total = 0.0;
    for (size_t i = 0; i < kids.size(); ++i) {
        const double w = kids[i]->boundedValue(p);
        if (!(w > 0.0)) continue;
        sum += w * of(i);
        total += w;
    }
    if (total > 0.0) return sum / total;
    return of(0);  // outside every child: the first's
}

}  // namespace blobflow
