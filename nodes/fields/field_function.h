// Compactly supported field functions of the distance to a skeleton.
//
// Every kernel is a profile k of the normalised distance x = r / R, scaled by a strength s:
// f(r) = s k(r / R) for r < R, 0 beyond, with k(0) = 1, k(1) = 0, k monotone decreasing on
// [0, 1] and k'(1) = 0, so the field is C1 at the edge of its support.
#pragma once

#include "nodes/core/geometry.h"

#include <string>
#include <vector>

namespace blobflow {

/// The profile of a field function. Names are those of the scene file's `kernel` parameter.
enum class KernelKind {
    /// "wyvill": Wyvill's soft-object polynomial 1 - 4/9 x^6 + 17/9 x^4 - 22/9 x^2;
    /// k(1/2) = 1/2, so a lone primitive of strength 1 has its surface at R/2. C1 at R.
    Wyvill,
    /// "cubic": (1 - x^2)^3, cubic in x^2 (the kernel of Wyvill, Galin & Guy's BlobTree).
    /// k(1/2) = 27/64; the surface of a lone strength-1 primitive is at R sqrt(1 - 2^(-1/3)),
    /// about 0.4542 R. C2 at R.
    Cubic,
    /// "metaball": Nishimura's piecewise quadratic, 1 - 3x^2 for x < 1/3, 3/2 (1 - x)^2 for
    /// 1/3 <= x < 1; k(1/3) = 2/3, k(1/2) = 3/8; the surface of a lone strength-1 primitive is
    /// at R (1 - 1/sqrt(3)), about 0.4226 R. C1 everywhere, at R/3 and at R included.
    Metaball,
};

/// Scene-file name of a kernel kind ("wyvill", "cubic", "metaball").
const char* kernelName(KernelKind kind);
/// Every kernel name, the default ("wyvill") first: the choices of the `kernel` parameter.
std::vector<std::string> kernelNames();
/// The kind named `name`. @throw ValueError for an unknown name.
KernelKind kernelKindFromName(const std::string& name);

/// A field function: profile, radius of influence and strength. Aggregate-initialised as
/// FieldKernel{R, s} it is Wyvill's soft-object polynomial.
struct FieldKernel {
    double radius = 1.0;    ///< radius of influence R, metres, > 0: the field is 0 at r >= R
    double strength = 1.0;  ///< s: the field value on the skeleton (any finite value)
    KernelKind kind = KernelKind::Wyvill;

    /// Field value at squared distance r2 (m^2, >= 0).
    double value(double r2) const;
    /// (df/dr) / r at squared distance r2 (per m^2): the gradient of f(|p - q|) is this times
    /// (p - q). Finite at r = 0, so no division by the distance is needed.
    double derivativeOverR(double r2) const;
    /// Field range over distances in [dMin, dMax] (metres, 0 <= dMin <= dMax). Exact, since
    /// the field is monotone in r.
    Interval interval(double dMin, double dMax) const;
};

/// Wyvill's soft-object polynomial, scaled by strength s:
///   f(r) = s (1 - 4/9 r^6/R^6 + 17/9 r^4/R^4 - 22/9 r^2/R^2) for r < R, else 0.
/// f(0) = s, f(R/2) = s/2, f(R) = 0, monotone decreasing in r on [0, R]. Converts to a
/// FieldKernel of kind Wyvill, so `PointPrimitive(c, WyvillSoft{R, s})` reads as it did.
struct WyvillSoft {
    double radius = 1.0;    ///< radius of influence R, metres, > 0
    double strength = 1.0;  ///< field value on the skeleton

    operator FieldKernel() const { return FieldKernel{radius, strength, KernelKind::Wyvill}; }

    /// Field value at squared distance r2.
    double value(double r2) const { return FieldKernel(*this).value(r2); }
    /// (df/dr) / r at squared distance r2: the gradient is this times (p - nearest skeleton point).
    double derivativeOverR(double r2) const { return FieldKernel(*this).derivativeOverR(r2); }
    /// Field range over distances in [dMin, dMax] (metres).
    Interval interval(double dMin, double dMax) const {
        return FieldKernel(*this).interval(dMin, dMax);
    }
};

}  // namespace blobflow
