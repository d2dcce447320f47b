#include "nodes/flat_tree.h"

#include "nodes/blends.h"
#include "nodes/material.h"
#include "nodes/operators.h"
#include "nodes/refinement.h"
#include "nodes/transform.h"

#include <glm/matrix.hpp>

#include <algorithm>
#include <stdexcept>

namespace blobflow {

namespace {

Vec3 applyPoint(const glm::dmat4& m, const Vec3& p) { return Vec3(m * glm::dvec4(p, 1.0)); }

bool overlaps(const Box3& a, const Box3& b) {
    return a.lo.x <= b.hi.x && b.lo.x <= a.hi.x && a.lo.y <= b.hi.y && b.lo.y <= a.hi.y &&
           a.lo.z <= b.hi.z && b.lo.z <= a.hi.z;
}

uint32_t countPrimitives(const Node& n) {
    const auto kids = n.children();
    if (kids.empty()) return 1;
    uint32_t c = 0;
    for (const NodePtr& k : kids) c += countPrimitives(*k);
    return c;
}

}  // namespace

FlatTree::FlatTree(const Node& root) { mMaxStack = size_t(compile(root, glm::dmat4(1.0), true)); }

int FlatTree::compile(const Node& node, const glm::dmat4& localFromWorld, bool identity) {
    // Nodes whose field is their only child's field, unchanged.
    if (dynamic_cast<const MaterialNode*>(&node) || dynamic_cast<const AnchorNode*>(&node))
        return compile(*node.children().front(), localFromWorld, identity);
    if (auto* t = dynamic_cast<const AffineTransform*>(&node))
        return compile(*t->children().front(),
                       glm::inverse(t->worldFromLocal()) * localFromWorld, false);

    FlatOp op;
    if (dynamic_cast<const SumBlend*>(&node)) op.kind = FlatOp::Sum;
    else if (dynamic_cast<const Union*>(&node)) op.kind = FlatOp::Union;
    else if (dynamic_cast<const Intersection*>(&node)) op.kind = FlatOp::Intersection;
    else if (dynamic_cast<const Difference*>(&node)) op.kind = FlatOp::Difference;
    else if (auto* s = dynamic_cast<const SuperBlend*>(&node)) {
        op.kind = FlatOp::SuperBlend;
        op.index = uint32_t(mExponents.size());
        mExponents.push_back(s->exponent());
    } else {
        // A primitive, or a node this form does not look into: one leaf.
        FlatLeaf leaf;
        leaf.node = &node;
        leaf.localFromWorld = localFromWorld;
        leaf.identity = identity;
        const Box3 local = node.bounds();
        leaf.worldBounds = identity ? local : transformBox(glm::inverse(localFromWorld), local);
        leaf.nonNegative = local.empty() || node.interval(local).lo >= 0.0;
        leaf.primitives = countPrimitives(node);
        op.kind = FlatOp::Leaf;
        op.index = uint32_t(mLeaves.size());
        mLeaves.push_back(leaf);
        mProgram.push_back(op);
        return 1;
    }
    const auto kids = node.children();
    int depth = 1;
    for (size_t i = 0; i < kids.size(); ++i)
        depth = std::max(depth, int(i) + compile(*kids[i], localFromWorld, identity));
    op.arity = uint16_t(kids.size());
    mProgram.push_back(op);
    return depth;
}

FlatProgram FlatTree::prune(const FlatProgram& program, const Box3& box, bool byInterval) const {
    // One pass with a stack of the children's code: where each starts in `out`, and whether it
    // is identically 0 in the box (then it emitted nothing), and whether it is non-negative.
    struct Entry {
        size_t start;
        bool zero;
        bool nonNegative;
    };
    FlatProgram out;
    out.reserve(program.size());
    std::vector<Entry> stack;
    for (const FlatOp& op : program) {
        if (op.kind == FlatOp::Leaf) {
            const FlatLeaf& leaf = mLeaves[op.index];
            bool reaches = overlaps(leaf.worldBounds, box);
            if (reaches && byInterval) {
                const Interval iv = leaf.node->interval(
                    leaf.identity ? box : transformBox(leaf.localFromWorld, box));
                reaches = !(iv.lo == 0.0 && iv.hi == 0.0);
            }
            stack.push_back({out.size(), !reaches, leaf.nonNegative});
            if (reaches) out.push_back(op);
            continue;
        }
        const size_t k = op.kind == FlatOp::DifferenceNoB ? 1 : op.arity;
        const size_t first = stack.size() - k;
        const size_t start = stack[first].start;
        size_t live = 0;
        bool allNonNegative = true;
        for (size_t i = first; i < stack.size(); ++i)
            if (!stack[i].zero) {
                ++live;
                allNonNegative = allNonNegative && stack[i].nonNegative;
            }
        const bool firstZero = stack[first].zero;
        stack.resize(first);
        auto zero = [&] {
            out.resize(start);  // drop the live children's code too
            stack.push_back({start, true, true});
        };
        auto keep = [&](FlatOp o, bool nonNegative) {
            out.push_back(o);
            stack.push_back({start, false, nonNegative});
        };
        auto passOn = [&](bool nonNegative) { stack.push_back({start, false, nonNegative}); };
        FlatOp o = op;
        switch (op.kind) {
            case FlatOp::Sum:
                if (live == 0) zero();
                else if (live == 1) passOn(allNonNegative);
                else keep((o.arity = uint16_t(live), o), allNonNegative);
                break;
            case FlatOp::SuperBlend:
                if (live == 0) zero();
                else keep((o.arity = uint16_t(live), o), true);
                break;
            case FlatOp::Union:
                if (live == 0) zero();
                else if (live == k) keep(o, allNonNegative || o.clampAtZero);
                else if (allNonNegative && live == 1) passOn(true);
                else {
                    // max with the dropped children's 0s
                    o.arity = uint16_t(live);
                    o.clampAtZero = o.clampAtZero || !allNonNegative;
                    keep(o, true);
                }
                break;
            case FlatOp::Intersection:
                if (live < k) zero();  // max(0, min(..., 0, ...)) = 0
                else keep(o, true);
                break;
            case FlatOp::Difference:
                if (firstZero) zero();
                else if (live == 1) keep((o.kind = FlatOp::DifferenceNoB, o.arity = 1, o), true);
                else keep(o, true);
                break;
            case FlatOp::DifferenceNoB:
                if (firstZero) zero();
                else keep(o, true);
                break;
            case FlatOp::Leaf: break;
        }
    }
    if (!stack.empty() && stack.back().zero) out.clear();
    return out;
}

Interval FlatTree::interval(const FlatProgram& program, const Box3& box) const {
    if (program.empty()) return {0.0, 0.0};
    std::vector<Interval> stack;
    stack.reserve(mMaxStack);
    std::vector<double> lo, hi;
    for (const FlatOp& op : program) {
        if (op.kind == FlatOp::Leaf) {
            const FlatLeaf& leaf = mLeaves[op.index];
            stack.push_back(
                leaf.node->interval(leaf.identity ? box : transformBox(leaf.localFromWorld, box)));
            continue;
        }
        const size_t k = op.kind == FlatOp::DifferenceNoB ? 1 : op.arity;
        const Interval* c = stack.data() + stack.size() - k;
        Interval r = c[0];
        switch (op.kind) {
            case FlatOp::Sum:
                for (size_t i = 1; i < k; ++i) r = {r.lo + c[i].lo, r.hi + c[i].hi};
                break;
            case FlatOp::SuperBlend:
                lo.resize(k);
                hi.resize(k);
                for (size_t i = 0; i < k; ++i) lo[i] = c[i].lo, hi[i] = c[i].hi;
                r = {SuperBlend::combine(lo.data(), k, mExponents[op.index]),
                     SuperBlend::combine(hi.data(), k, mExponents[op.index])};
                break;
            case FlatOp::Union:
                for (size_t i = 1; i < k; ++i) r = {std::max(r.lo, c[i].lo), std::max(r.hi, c[i].hi)};
                if (op.clampAtZero) r = {std::max(0.0, r.lo), std::max(0.0, r.hi)};
                break;
            case FlatOp::Intersection:
                for (size_t i = 1; i < k; ++i) r = {std::min(r.lo, c[i].lo), std::min(r.hi, c[i].hi)};
                r = {std::max(0.0, r.lo), std::max(0.0, r.hi)};
                break;
            case FlatOp::Difference: {
                const Interval nb{2.0 * kThreshold - c[1].hi, 2.0 * kThreshold - c[1].lo};
                r = {std::max(0.0, std::min(c[0].lo, nb.lo)), std::max(0.0, std::min(c[0].hi, nb.hi))};
                break;
            }
            case FlatOp::DifferenceNoB:
                r = {std::max(0.0, std::min(c[0].lo, 2.0 * kThreshold)),
                     std::max(0.0, std::min(c[0].hi, 2.0 * kThreshold))};
                break;
            case FlatOp::Leaf: break;
        }
        stack.resize(stack.size() - k);
        stack.push_back(r);
    }
    return stack.back();
}

uint64_t FlatTree::evaluate(const FlatProgram& program, const Vec3* points, size_t n, double* out,
                            double* stack) const {
    if (program.empty()) {
        std::fill(out, out + n, 0.0);
        return 0;
    }
    uint64_t evaluations = 0;
    size_t top = 0;  // number of n-value rows on the stack
    std::vector<double> f;
    for (const FlatOp& op : program) {
        if (op.kind == FlatOp::Leaf) {
            const FlatLeaf& leaf = mLeaves[op.index];
            double* r = stack + top * n;
            uint64_t done = 0;
            for (size_t i = 0; i < n; ++i) {
                if (!leaf.worldBounds.contains(points[i])) {
                    r[i] = 0.0;  // outside the support: exactly 0
                    continue;
                }
                r[i] = leaf.node->value(leaf.identity ? points[i]
                                                      : applyPoint(leaf.localFromWorld, points[i]));
                ++done;
            }
            evaluations += done * leaf.primitives;
            ++top;
            continue;
        }
        const size_t k = op.kind == FlatOp::DifferenceNoB ? 1 : op.arity;
        double* c = stack + (top - k) * n;  // child j's value at point i: c[j * n + i]
        switch (op.kind) {
            case FlatOp::Sum:
                for (size_t j = 1; j < k; ++j)
                    for (size_t i = 0; i < n; ++i) c[i] += c[j * n + i];
                break;
            case FlatOp::SuperBlend:
                f.resize(k);
                for (size_t i = 0; i < n; ++i) {
                    for (size_t j = 0; j < k; ++j) f[j] = c[j * n + i];
                    c[i] = SuperBlend::combine(f.data(), k, mExponents[op.index]);
                }
                break;
            case FlatOp::Union:
                for (size_t j = 1; j < k; ++j)
                    for (size_t i = 0; i < n; ++i) c[i] = std::max(c[i], c[j * n + i]);
                if (op.clampAtZero)
                    for (size_t i = 0; i < n; ++i) c[i] = std::max(0.0, c[i]);
                break;
            case FlatOp::Intersection:
                for (size_t j = 1; j < k; ++j)
                    for (size_t i = 0; i < n; ++i) c[i] = std::min(c[i], c[j * n + i]);
                for (size_t i = 0; i < n; ++i) c[i] = std::max(0.0, c[i]);
                break;
            case FlatOp::Difference:
                for (size_t i = 0; i < n; ++i)
                    c[i] = c[i] <= 0.0 ? 0.0
                                       : std::max(0.0, std::min(c[i], 2.0 * kThreshold - c[n + i]));
                break;
            case FlatOp::DifferenceNoB:
                for (size_t i = 0; i < n; ++i)
                    c[i] = c[i] <= 0.0 ? 0.0 : std::max(0.0, std::min(c[i], 2.0 * kThreshold));
                break;
            case FlatOp::Leaf: break;
        }
        top -= k - 1;
    }
    std::copy(stack, stack + n, out);
    return evaluations;
}

uint64_t FlatTree::leavesReaching(const FlatProgram& program, const Vec3& p) const {
    uint64_t count = 0;
    for (const FlatOp& op : program) {
        if (op.kind != FlatOp::Leaf) continue;
        const FlatLeaf& leaf = mLeaves[op.index];
        if (!leaf.worldBounds.contains(p)) continue;
        const double v =
            leaf.node->value(leaf.identity ? p : applyPoint(leaf.localFromWorld, p));
        if (v != 0.0) count += leaf.primitives;
    }
    return count;
}

}  // namespace blobflow
