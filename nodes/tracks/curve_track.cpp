#include "nodes/tracks/curve_track.h"

#include "core/value_error.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace blobflow {

template <typename T>
NurbsCurve<T>::NurbsCurve(int degree, std::vector<T> points, std::vector<double> weights,
                          std::vector<double> knots)
    : mDegree(degree),
      mPoints(std::move(points)),
      mWeights(std::move(weights)),
      mKnots(std::move(knots)) {
    const size_t n = mPoints.size();
    if (degree < 1) throw ValueError("degree must be >= 1");
    if (n < size_t(degree) + 1)
        throw ValueError("a curve of degree " + std::to_string(degree) + " needs at least " +
                         std::to_string(degree + 1) + " control points, got " + std::to_string(n));
    if (mWeights.size() != n)
        throw ValueError("expected " + std::to_string(n) +
                         " weights (one per control point), got " +
                         std::to_string(mWeights.size()));
    for (double w : mWeights)
        if (!(w > 0.0) || !std::isfinite(w)) throw ValueError("weights must be > 0");
    if (mKnots.size() != n + degree + 1)
        throw ValueError("expected " + std::to_string(n + degree + 1) +
                         " knots (control points + degree + 1), got " +
                         std::to_string(mKnots.size()));
    for (size_t i = 1; i < mKnots.size(); ++i)
        if (!(mKnots[i] >= mKnots[i - 1])) throw ValueError("knots must be non-decreasing");
    if (!(mKnots[degree] < mKnots[n])) throw ValueError("the knot domain is empty");
}

template <typename T>
std::vector<double> NurbsCurve<T>::clampedUniformKnots(size_t n, int p) {
    std::vector<double> k(size_t(p) + 1, 0.0);
    const size_t inner = n - size_t(p) - 1;
    for (size_t i = 1; i <= inner; ++i) k.push_back(double(i) / double(inner + 1));
    k.insert(k.end(), size_t(p) + 1, 1.0);
    return k;
}

template <typename T>
size_t NurbsCurve<T>::span(double u) const {
    // The last non-empty span [k_i, k_{i+1}) holding u; u = uMax belongs to the last span.
    const size_t n = mPoints.size();
    if (u >= mKnots[n]) {
        size_t i = n - 1;
        while (i > size_t(mDegree) && mKnots[i] == mKnots[n]) --i;
        return i;
    }
    const auto it = std::upper_bound(mKnots.begin() + mDegree, mKnots.begin() + n + 1, u);
    return size_t(it - mKnots.begin()) - 1;
}

template <typename T>
void NurbsCurve<T>::basis(size_t i, double u, std::vector<double>& N,
                          std::vector<double>& dN) const {
    // The NURBS Book A2.3 for the first derivative: the triangular table of degree 0..p basis
    // functions; derivatives from the degree p-1 row.
    const int p = mDegree;
    std::vector<std::vector<double>> ndu(p + 1, std::vector<double>(p + 1, 0.0));
    std::vector<double> left(p + 1), right(p + 1);
    ndu[0][0] = 1.0;
    for (int j = 1; j <= p; ++j) {
        left[j] = u - mKnots[i + 1 - j];
        right[j] = mKnots[i + j] - u;
        double saved = 0.0;
        for (int r = 0; r < j; ++r) {
            ndu[j][r] = right[r + 1] + left[j - r];  // knot differences (lower triangle)
            const double temp = ndu[r][j - 1] / ndu[j][r];
            ndu[r][j] = saved + right[r + 1] * temp;  // basis functions (upper triangle)
            saved = left[j - r] * temp;
        }
        ndu[j][j] = saved;
    }
    N.assign(p + 1, 0.0);
    dN.assign(p + 1, 0.0);
    for (int j = 0; j <= p; ++j) N[j] = ndu[j][p];
    for (int r = 0; r <= p; ++r) {
        // N'_{i-p+r,p} = p (N_{i-p+r,p-1} / (k_{i+r} - k_{i-p+r}) - N_{i-p+r+1,p-1} / (k_{i+r+1} -
        // k_{i-p+r+1}))
        double d = 0.0;
        if (r >= 1) d += ndu[r - 1][p - 1] / ndu[p][r - 1];
        if (r <= p - 1) d -= ndu[r][p - 1] / ndu[p][r];
        dN[r] = p * d;
    }
}

template <typename T>
typename NurbsCurve<T>::Sums NurbsCurve<T>::sums(double u) const {
    u = std::clamp(u, uMin(), uMax());
    const size_t s = span(u);
    std::vector<double> N, dN;
    basis(s, u, N, dN);
    Sums out{T(0.0), T(0.0), 0.0, 0.0};
    for (int j = 0; j <= mDegree; ++j) {
        const size_t k = s - mDegree + j;
        out.a = out.a + mPoints[k] * (N[j] * mWeights[k]);
        out.da = out.da + mPoints[k] * (dN[j] * mWeights[k]);
        out.w += N[j] * mWeights[k];
        out.dw += dN[j] * mWeights[k];
    }
    return out;
}

template <typename T>
T NurbsCurve<T>::evaluate(double u) const {
    const Sums m = sums(u);
    return m.a * (1.0 / m.w);
}

template <typename T>
T NurbsCurve<T>::derivative(double u) const {
    // C = A / w, so C' = (A' - w' C) / w.
    const Sums m = sums(u);
    const T c = m.a * (1.0 / m.w);
    return (m.da - c * m.dw) * (1.0 / m.w);
}

template <typename T>
CurveTrack<T>::CurveTrack(NurbsCurve<T> curve, double start, double end, TrackKind kind)
    : mCurve(std::move(curve)), mStart(start), mEnd(end), mKind(kind) {
    if (!(end > start)) throw ValueError("a curve track needs end > start");
}

template <typename T>
double CurveTrack<T>::parameter(double t) const {
    const double s = std::clamp((t - mStart) / (mEnd - mStart), 0.0, 1.0);
    return mCurve.uMin() + s * (mCurve.uMax() - mCurve.uMin());
}

template <typename T>
T CurveTrack<T>::at(double t) const {
    return mCurve.evaluate(parameter(t));
}

template <typename T>
T CurveTrack<T>::derivative(double t) const {
    if (t < mStart || t > mEnd) return T(0.0);  // held constant outside its time span
    const double dudt = (mCurve.uMax() - mCurve.uMin()) / (mEnd - mStart);
    return mCurve.derivative(parameter(t)) * dudt;
}

template class NurbsCurve<double>;
template class NurbsCurve<Vec3>;
template class CurveTrack<double>;
template class CurveTrack<Vec3>;

}  // namespace blobflow
