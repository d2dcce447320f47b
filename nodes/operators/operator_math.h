// The per-point formulas of the operators, written once: the nodes (operators.cpp, blends.cpp)
// and the flat evaluator (flat_tree.cpp) both call these, the flat one inside its loops over
// points, where they inline to the same code as the expressions they replace.
#pragma once

#include "nodes/core/geometry.h"
#include "nodes/core/node.h"

#include <algorithm>

namespace blobflow::opmath {

/// Summation blend of two fields (and of two clique members).
inline double sum(double a, double b) { return a + b; }
/// CSG union of two fields (and the larger of two clique sums).
inline double unite(double a, double b) { return std::max(a, b); }
/// CSG intersection of two fields, before clampAtZero.
inline double intersect(double a, double b) { return std::min(a, b); }
/// max(0, f): an intersection's result, a union or blend whose dropped children's 0 could win.
inline double clampAtZero(double f) { return std::max(0.0, f); }
/// CSG difference A minus B: max(0, min(fA, 2T - fB)), T = kThreshold; 0 where fA <= 0 (so B
/// need not be evaluated there).
inline double difference(double fa, double fb) {
    return fa <= 0.0 ? 0.0 : std::max(0.0, std::min(fa, 2.0 * kThreshold - fb));
}

/// The same formulas over intervals: each is non-decreasing in A (and non-increasing in B for
/// the difference), so the bounds come from the bounds.
inline Interval sum(const Interval& a, const Interval& b) { return {a.lo + b.lo, a.hi + b.hi}; }
inline Interval unite(const Interval& a, const Interval& b) {
    return {std::max(a.lo, b.lo), std::max(a.hi, b.hi)};
}
inline Interval intersect(const Interval& a, const Interval& b) {
    return {std::min(a.lo, b.lo), std::min(a.hi, b.hi)};
}
inline Interval clampAtZero(const Interval& f) {
    return {std::max(0.0, f.lo), std::max(0.0, f.hi)};
}
inline Interval difference(const Interval& a, const Interval& b) {
    const Interval nb{2.0 * kThreshold - b.hi, 2.0 * kThreshold - b.lo};
    return {std::max(0.0, std::min(a.lo, nb.lo)), std::max(0.0, std::min(a.hi, nb.hi))};
}

}  // namespace blobflow::opmath
