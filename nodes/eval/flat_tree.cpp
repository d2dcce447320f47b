#include "nodes/eval/flat_tree.h"

#include "nodes/core/material.h"
#include "nodes/operators/blends.h"
#include "nodes/operators/operator_math.h"
#include "nodes/operators/operators.h"
#include "nodes/operators/refinement.h"
#include "nodes/operators/transform.h"

#include <glm/matrix.hpp>

#include <algorithm>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <string>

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

FlatTree::FlatTree(const Node& root) {
    mMaxStack = size_t(compile(root, glm::dmat4(1.0), true, MaterialAbove{}));
}

FlatOp::Kind flatOpOf(FlatForm form) {
    // Indexed by FlatForm, in its order.
    static constexpr FlatOp::Kind kOps[] = {FlatOp::Leaf,       FlatOp::Leaf,
                                            FlatOp::Leaf,       FlatOp::Leaf,
                                            FlatOp::Sum,        FlatOp::SuperBlend,
                                            FlatOp::Union,      FlatOp::Intersection,
                                            FlatOp::Difference, FlatOp::ControlledBlend,
                                            FlatOp::Leaf};
    static_assert(std::size(kOps) == size_t(FlatForm::Builder) + 1);
    return size_t(form) < std::size(kOps) ? kOps[size_t(form)] : FlatOp::Leaf;
}

int FlatTree::compile(const Node& node, const glm::dmat4& localFromWorld, bool identity,
                      const MaterialAbove& material) {
    // By the node's row of the kind table: every form has its case (no default), so a kind is
    // never flattened by accident as a slow opaque leaf.
    FlatOp op;
    const ControlledBlend* cb = nullptr;
    switch (flatFormOf(node.kind())) {
        case FlatForm::PassThrough: {
            // A material node gives its material to the whole subtree: the outermost one wins.
            const bool sets = node.kind() == NodeKind::Material && !material.node;
            return compile(*node.children().front(), localFromWorld, identity,
                           sets ? MaterialAbove{&node, localFromWorld, identity} : material);
        }
        case FlatForm::Transform: {
            const auto& t = static_cast<const AffineTransform&>(node);
            return compile(*t.children().front(), glm::inverse(t.worldFromLocal()) * localFromWorld,
                           false, material);
        }
        case FlatForm::Primitive:
        case FlatForm::Opaque:
            return compileLeaf(node, localFromWorld, identity, material);
        case FlatForm::Builder:  // it builds nodes of other kinds: no node is of its kind
            throw std::logic_error(std::string("flat tree: a node of builder kind ") +
                                   node.typeName());
        case FlatForm::Sum:
        case FlatForm::Union:
        case FlatForm::Intersection:
        case FlatForm::Difference:
            break;
        case FlatForm::SuperBlend:
            op.index = uint32_t(mExponents.size());
            mExponents.push_back(static_cast<const SuperBlend&>(node).exponent());
            break;
        case FlatForm::ControlledBlend:
            cb = &static_cast<const ControlledBlend&>(node);
            op.index = uint32_t(cb->cliques().size());
            break;
    }
    op.kind = flatOpOf(flatFormOf(node.kind()));
    const auto kids = node.children();
    if (kids.size() > 0xffff)
        throw std::length_error("flat tree: an operator with over 65535 children");
    int depth = 1;
    for (size_t i = 0; i < kids.size(); ++i)
        depth = std::max(depth, int(i) + compile(*kids[i], localFromWorld, identity, material));
    op.arity = uint16_t(kids.size());
    mProgram.push_back(op);
    if (cb) {
        for (const std::vector<size_t>& clique : cb->cliques()) {
            mProgram.push_back({FlatOp::Clique, false, uint16_t(clique.size()), 0});
            for (size_t i : clique) mProgram.push_back({FlatOp::Member, false, 0, uint32_t(i)});
        }
        depth = std::max(depth, int(kids.size()) + 2);  // two scratch rows above the children
    }
    return depth;
}

int FlatTree::compileLeaf(const Node& node, const glm::dmat4& localFromWorld, bool identity,
                          const MaterialAbove& material) {
    FlatLeaf leaf;
    leaf.materialNode = material.node;
    leaf.materialFromWorld = material.fromWorld;
    leaf.materialIdentity = material.identity;
    leaf.node = &node;
    leaf.localFromWorld = localFromWorld;
    leaf.identity = identity;
    const Box3 local = node.bounds();
    leaf.worldBounds = identity ? local : transformBox(glm::inverse(localFromWorld), local);
    leaf.nonNegative = local.empty() || node.interval(local).lo >= 0.0;
    leaf.primitives = countPrimitives(node);
    FlatOp op;
    op.kind = FlatOp::Leaf;
    op.index = uint32_t(mLeaves.size());
    mLeaves.push_back(leaf);
    mProgram.push_back(op);
    return 1;
}

FlatProgram FlatTree::prune(const FlatProgram& program, const Box3& box, bool byInterval) const {
    return pruneWith(program, [&](const FlatOp& op, size_t) {
        const FlatLeaf& leaf = mLeaves[op.index];
        if (!overlaps(leaf.worldBounds, box)) return false;
        if (!byInterval) return true;
        const Interval iv =
            leaf.node->interval(leaf.identity ? box : transformBox(leaf.localFromWorld, box));
        return !(iv.lo == 0.0 && iv.hi == 0.0);
    });
}

FlatProgram FlatTree::prune(const FlatProgram& program, const Box3& box,
                            const std::vector<Interval>& leafIntervals) const {
    return pruneWith(program, [&](const FlatOp& op, size_t n) {
        const Interval& iv = leafIntervals.at(n);
        return overlaps(mLeaves[op.index].worldBounds, box) && !(iv.lo == 0.0 && iv.hi == 0.0);
    });
}

template <class Reaches>
FlatProgram FlatTree::pruneWith(const FlatProgram& program, Reaches reachesLeaf) const {
    // One pass with a stack of the children's code (PruneEntry: where each starts in `out`,
    // whether it is identically 0 in the box, then it emitted nothing, whether non-negative).
    using Entry = PruneEntry;
    FlatProgram out;
    out.reserve(program.size());
    std::vector<Entry> stack;
    size_t leafCount = 0;
    for (size_t pc = 0; pc < program.size(); ++pc) {
        const FlatOp& op = program[pc];
        if (op.kind == FlatOp::ControlledBlend) {
            pc = pruneControlledBlend(program, pc, out, stack);
            continue;
        }
        if (op.kind == FlatOp::Leaf) {
            const bool reaches = reachesLeaf(op, leafCount++);
            stack.push_back({out.size(), !reaches, mLeaves[op.index].nonNegative});
            if (reaches) out.push_back(op);
            continue;
        }
        pruneOperator(op, out, stack);
    }
    if (!stack.empty() && stack.back().zero) out.clear();
    return out;
}

void FlatTree::pruneOperator(const FlatOp& op, FlatProgram& out,
                             std::vector<PruneEntry>& stack) const {
    // The operator's children are the top k entries: how many are live (not 0 in the box) and
    // whether those are all non-negative decide what is left of it.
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
            if (live == 0)
                zero();
            else if (live == 1)
                passOn(allNonNegative);
            else
                keep((o.arity = uint16_t(live), o), allNonNegative);
            break;
        case FlatOp::SuperBlend:
            if (live == 0)
                zero();
            else
                keep((o.arity = uint16_t(live), o), true);
            break;
        case FlatOp::Union:
            if (live == 0)
                zero();
            else if (live == k)
                keep(o, allNonNegative || o.clampAtZero);
            else if (allNonNegative && live == 1)
                passOn(true);
            else {
                // max with the dropped children's 0s
                o.arity = uint16_t(live);
                o.clampAtZero = o.clampAtZero || !allNonNegative;
                keep(o, true);
            }
            break;
        case FlatOp::Intersection:
            if (live < k)
                zero();  // max(0, min(..., 0, ...)) = 0
            else
                keep(o, true);
            break;
        case FlatOp::Difference:
            if (firstZero)
                zero();
            else if (live == 1)
                keep((o.kind = FlatOp::DifferenceNoB, o.arity = 1, o), true);
            else
                keep(o, true);
            break;
        case FlatOp::DifferenceNoB:
            if (firstZero)
                zero();
            else
                keep(o, true);
            break;
        default:
            break;
    }
}

namespace {

/// Which cliques of a controlled blend to keep: a clique inside another whose extra members are
/// non-negative never has the larger sum; of equal ones the first is kept. (The relation is a
/// strict order, so every dropped clique is dominated by a kept one.)
std::vector<char> undominatedCliques(const std::vector<std::vector<uint32_t>>& cliques,
                                     const std::vector<char>& liveNonNegative) {
    std::vector<char> keep(cliques.size(), 1);
    for (size_t a = 0; a < cliques.size(); ++a) {
        for (size_t b = 0; b < cliques.size() && keep[a]; ++b) {
            if (a == b || cliques[b].size() < cliques[a].size()) continue;
            if (cliques[b].size() == cliques[a].size()) {
                if (b < a && cliques[b] == cliques[a]) keep[a] = 0;
                continue;
            }
            if (!std::includes(cliques[b].begin(), cliques[b].end(), cliques[a].begin(),
                               cliques[a].end()))
                continue;
            bool extrasNonNegative = true;
            for (uint32_t m : cliques[b])
                if (!std::binary_search(cliques[a].begin(), cliques[a].end(), m))
                    extrasNonNegative = extrasNonNegative && liveNonNegative[m];
            if (extrasNonNegative) keep[a] = 0;
        }
    }
    return keep;
}

}  // namespace

size_t FlatTree::pruneControlledBlend(const FlatProgram& program, size_t pc, FlatProgram& out,
                                      std::vector<PruneEntry>& stack) const {
    const FlatOp& op = program[pc];
    const size_t k = op.arity;
    const size_t first = stack.size() - k;
    const size_t start = stack[first].start;
    // The live children's new positions (the pruned code keeps their order), -1 if dropped.
    std::vector<int> position(k, -1);
    std::vector<char> liveNonNegative;
    bool allNonNegative = true;
    for (size_t j = 0; j < k; ++j) {
        const PruneEntry& e = stack[first + j];
        if (e.zero) continue;
        position[j] = int(liveNonNegative.size());
        liveNonNegative.push_back(e.nonNegative);
        allNonNegative = allNonNegative && e.nonNegative;
    }
    const size_t live = liveNonNegative.size();
    // Each clique without its dropped members (sorted, as the positions keep the order).
    std::vector<std::vector<uint32_t>> cliques;
    bool lostClique = false;  // a clique with no member left: its sum 0 takes part in the max
    size_t q = pc + 1;
    for (uint32_t c = 0; c < op.index; ++c) {
        const FlatOp& head = program[q++];
        std::vector<uint32_t> members;
        for (uint16_t m = 0; m < head.arity; ++m) {
            const int at = position[program[q++].index];
            if (at >= 0) members.push_back(uint32_t(at));
        }
        if (members.empty())
            lostClique = true;
        else
            cliques.push_back(std::move(members));
    }
    const size_t last = q - 1;
    stack.resize(first);
    if (live == 0) {
        out.resize(start);
        stack.push_back({start, true, true});
        return last;
    }
    const std::vector<char> keep = undominatedCliques(cliques, liveNonNegative);
    size_t kept = 0;
    for (char c : keep) kept += c;
    const bool clamp = op.clampAtZero || (lostClique && !allNonNegative);
    const bool nonNegative = clamp || allNonNegative;
    if (kept == 1 && !clamp) {
        // One clique left: it holds every live child (each child's clique, or one that
        // dominates it, is kept), so the blend is their sum.
        if (live > 1) out.push_back({FlatOp::Sum, false, uint16_t(live), 0});
        stack.push_back({start, false, nonNegative});
        return last;
    }
    out.push_back({FlatOp::ControlledBlend, clamp, uint16_t(live), uint32_t(kept)});
    for (size_t a = 0; a < cliques.size(); ++a) {
        if (!keep[a]) continue;
        out.push_back({FlatOp::Clique, false, uint16_t(cliques[a].size()), 0});
        for (uint32_t m : cliques[a]) out.push_back({FlatOp::Member, false, 0, m});
    }
    stack.push_back({start, false, nonNegative});
    return last;
}

Interval FlatTree::interval(const FlatProgram& program, const Box3& box,
                            std::vector<Interval>* leafIntervals) const {
    if (leafIntervals) leafIntervals->clear();
    if (program.empty()) return {0.0, 0.0};
    auto leafInterval = [&](const FlatOp& op) {
        const FlatLeaf& leaf = mLeaves[op.index];
        const Interval iv =
            leaf.node->interval(leaf.identity ? box : transformBox(leaf.localFromWorld, box));
        if (leafIntervals) leafIntervals->push_back(iv);
        return iv;
    };
    if (program.size() == 1) return leafInterval(program[0]);  // most small regions: no stack
    std::vector<Interval> stack;
    stack.reserve(mMaxStack);
    std::vector<double> lo, hi;
    for (size_t pc = 0; pc < program.size(); ++pc) {
        const FlatOp& op = program[pc];
        if (op.kind == FlatOp::Leaf) {
            stack.push_back(leafInterval(op));
            continue;
        }
        const size_t k = op.kind == FlatOp::DifferenceNoB ? 1 : op.arity;
        const Interval* c = stack.data() + stack.size() - k;
        Interval r = c[0];
        switch (op.kind) {
            case FlatOp::Sum:
                for (size_t i = 1; i < k; ++i) r = opmath::sum(r, c[i]);
                break;
            case FlatOp::SuperBlend:
                lo.resize(k);
                hi.resize(k);
                for (size_t i = 0; i < k; ++i) lo[i] = c[i].lo, hi[i] = c[i].hi;
                r = {SuperBlend::combine(lo.data(), k, mExponents[op.index]),
                     SuperBlend::combine(hi.data(), k, mExponents[op.index])};
                break;
            case FlatOp::Union:
                for (size_t i = 1; i < k; ++i) r = opmath::unite(r, c[i]);
                if (op.clampAtZero) r = opmath::clampAtZero(r);
                break;
            case FlatOp::Intersection:
                for (size_t i = 1; i < k; ++i) r = opmath::intersect(r, c[i]);
                r = opmath::clampAtZero(r);
                break;
            case FlatOp::Difference:
                r = opmath::difference(c[0], c[1]);
                break;
            case FlatOp::DifferenceNoB:
                r = opmath::difference(c[0], Interval{0.0, 0.0});
                break;
            case FlatOp::ControlledBlend: {
                const double inf = std::numeric_limits<double>::infinity();
                r = {-inf, -inf};
                for (uint32_t q = 0; q < op.index; ++q) {
                    const uint16_t size = program[++pc].arity;
                    Interval sum{0.0, 0.0};
                    for (uint16_t m = 0; m < size; ++m)
                        sum = opmath::sum(sum, c[program[++pc].index]);
                    r = opmath::unite(r, sum);
                }
                if (op.clampAtZero) r = opmath::clampAtZero(r);
                break;
            }
            default:
                break;
        }
        stack.resize(stack.size() - k);
        stack.push_back(r);
    }
    return stack.back();
}

// (Over 80 lines: the flat evaluator's one loop over the program, a short case per op kind;
// split into functions, the hot loop would pay a call and its arguments for every op.)
uint64_t FlatTree::evaluate(const FlatProgram& program, const Vec3* points, size_t n, double* out,
                            double* stack, FlatHooks* hooks) const {
    if (program.empty()) {
        std::fill(out, out + n, 0.0);
        return 0;
    }
    uint64_t evaluations = 0;
    size_t top = 0;  // number of n-value rows on the stack
    std::vector<double> f;
    for (size_t pc = 0; pc < program.size(); ++pc) {
        const FlatOp& op = program[pc];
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
            if (hooks) hooks->leaf(top, op.index, r);
            ++top;
            continue;
        }
        const size_t k = op.kind == FlatOp::DifferenceNoB ? 1 : op.arity;
        double* c = stack + (top - k) * n;  // child j's value at point i: c[j * n + i]
        if (hooks) hooks->combine(op, top - k, k, c);
        switch (op.kind) {
            case FlatOp::Sum:
                for (size_t j = 1; j < k; ++j)
                    for (size_t i = 0; i < n; ++i) c[i] = opmath::sum(c[i], c[j * n + i]);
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
                    for (size_t i = 0; i < n; ++i) c[i] = opmath::unite(c[i], c[j * n + i]);
                if (op.clampAtZero)
                    for (size_t i = 0; i < n; ++i) c[i] = opmath::clampAtZero(c[i]);
                break;
            case FlatOp::Intersection:
                for (size_t j = 1; j < k; ++j)
                    for (size_t i = 0; i < n; ++i) c[i] = opmath::intersect(c[i], c[j * n + i]);
                for (size_t i = 0; i < n; ++i) c[i] = opmath::clampAtZero(c[i]);
                break;
            case FlatOp::Difference:
                for (size_t i = 0; i < n; ++i) c[i] = opmath::difference(c[i], c[n + i]);
                break;
            case FlatOp::DifferenceNoB:
                for (size_t i = 0; i < n; ++i) c[i] = opmath::difference(c[i], 0.0);
                break;
            case FlatOp::ControlledBlend: {
                double* best = stack + top * n;  // the two scratch rows above the children
                double* sum = best + n;
                for (uint32_t q = 0; q < op.index; ++q) {
                    const uint16_t size = program[++pc].arity;
                    double* acc = q == 0 ? best : sum;
                    const double* firstMember = c + program[++pc].index * n;
                    std::copy(firstMember, firstMember + n, acc);
                    for (uint16_t m = 1; m < size; ++m) {
                        const double* child = c + program[++pc].index * n;
                        for (size_t i = 0; i < n; ++i) acc[i] = opmath::sum(acc[i], child[i]);
                    }
                    if (q > 0)
                        for (size_t i = 0; i < n; ++i) best[i] = opmath::unite(best[i], sum[i]);
                }
                if (op.clampAtZero)
                    for (size_t i = 0; i < n; ++i) best[i] = opmath::clampAtZero(best[i]);
                std::copy(best, best + n, c);
                break;
            }
            default:
                break;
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
        const double v = leaf.node->value(leaf.identity ? p : applyPoint(leaf.localFromWorld, p));
        if (v != 0.0) count += leaf.primitives;
    }
    return count;
}

}  // namespace blobflow
