// Curve tracks: Bezier, B-spline and NURBS curves of scalars or points, as a value over time or a
// 3D path with its tangent.
#pragma once

#include "nodes/tracks/track.h"

#include <vector>

namespace blobflow {

/// A NURBS curve: degree p, n control points with weights, n + p + 1 non-decreasing knots.
/// B-splines have unit weights; a Bezier curve is the B-spline with knots [0]*(p+1) + [1]*(p+1).
/// Evaluated with Cox-de Boor basis functions (The NURBS Book, A2.2 and A2.3).
template <typename T>
class NurbsCurve {
public:
    /// @throw ValueError naming the broken rule: degree >= 1, n >= p + 1 points, n weights > 0,
    /// n + p + 1 knots, non-decreasing, with knots[p] < knots[n].
    NurbsCurve(int degree, std::vector<T> points, std::vector<double> weights,
               std::vector<double> knots);

    /// Clamped uniform knots for n points of degree p: p + 1 zeros, evenly spaced inner knots,
    /// p + 1 ones. The curve starts at the first point and ends at the last.
    static std::vector<double> clampedUniformKnots(size_t n, int degree);

    /// Parameter domain [knots[p], knots[n]].
    double uMin() const { return mKnots[mDegree]; }
    double uMax() const { return mKnots[mPoints.size()]; }

    /// C(u), u clamped to the domain.
    T evaluate(double u) const;
    /// dC/du, u clamped to the domain (one-sided at the ends).
    T derivative(double u) const;

    int degree() const { return mDegree; }
    const std::vector<T>& points() const { return mPoints; }
    const std::vector<double>& weights() const { return mWeights; }
    const std::vector<double>& knots() const { return mKnots; }

private:
    size_t span(double u) const;
    /// Basis functions N_{span-p..span, p}(u) and their first derivatives.
    void basis(size_t span, double u, std::vector<double>& n, std::vector<double>& dn) const;
    /// The weighted sums at u (clamped) that C and C' come from: C = a / w, C' = (da - C dw) / w.
    struct Sums {
        T a, da;
        double w, dw;
    };
    Sums sums(double u) const;

    int mDegree;
    std::vector<T> mPoints;
    std::vector<double> mWeights;
    std::vector<double> mKnots;
};

/// A curve as a track: time start..end maps linearly onto the curve's domain; held at the ends
/// outside it. derivative() is the analytic tangent per second.
template <typename T>
class CurveTrack final : public Track<T> {
public:
    /// @param kind Bezier, Bspline or Nurbs: the kind it was read as.
    /// @throw ValueError unless end > start.
    CurveTrack(NurbsCurve<T> curve, double start, double end, TrackKind kind);
    T at(double t) const override;
    T derivative(double t) const override;
    TrackKind kind() const override { return mKind; }
    const NurbsCurve<T>& curve() const { return mCurve; }

private:
    double parameter(double t) const;

    NurbsCurve<T> mCurve;
    double mStart, mEnd;
    TrackKind mKind;
};

extern template class NurbsCurve<double>;
extern template class NurbsCurve<Vec3>;
extern template class CurveTrack<double>;
extern template class CurveTrack<Vec3>;

}  // namespace blobflow
