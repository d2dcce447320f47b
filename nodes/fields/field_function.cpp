#include "nodes/fields/field_function.h"

#include "core/value_error.h"

#include <algorithm>
#include <cmath>

namespace blobflow {

namespace {

struct KernelEntry {
    KernelKind kind;
    const char* name;
};

// Default first: it is the default of every primitive's `kernel` parameter.
constexpr KernelEntry kKernels[] = {
    {KernelKind::Wyvill, "wyvill"},
    {KernelKind::Cubic, "cubic"},
    {KernelKind::Metaball, "metaball"},
};

}  // namespace

const char* kernelName(KernelKind kind) {
    for (const KernelEntry& k : kKernels)
        if (k.kind == kind) return k.name;
    return "unknown";
}

std::vector<std::string> kernelNames() {
    std::vector<std::string> names;
    for (const KernelEntry& k : kKernels) names.emplace_back(k.name);
    return names;
}

KernelKind kernelKindFromName(const std::string& name) {
    for (const KernelEntry& k : kKernels)
        if (name == k.name) return k.kind;
    throw ValueError("unknown field function \"" + name +
                     "\" (expected wyvill, cubic or metaball)");
}

double FieldKernel::value(double r2) const {
    const double x2 = r2 / (radius * radius);  // (r / R)^2
    if (x2 >= 1.0) return 0.0;
    switch (kind) {
        case KernelKind::Wyvill: {
            const double x4 = x2 * x2;
            return strength * (1.0 - (4.0 / 9.0) * x4 * x2 + (17.0 / 9.0) * x4 - (22.0 / 9.0) * x2);
        }
        case KernelKind::Cubic: {
            const double u = 1.0 - x2;
            return strength * u * u * u;
        }
        case KernelKind::Metaball: {
            if (x2 < 1.0 / 9.0) return strength * (1.0 - 3.0 * x2);
            const double u = 1.0 - std::sqrt(x2);
            return strength * 1.5 * u * u;
        }
    }
    return 0.0;
}

double FieldKernel::derivativeOverR(double r2) const {
    const double R2 = radius * radius;
    const double x2 = r2 / R2;
    if (x2 >= 1.0) return 0.0;
    // With x = r / R: df/dr / r = s k'(x) / (x R^2).
    switch (kind) {
        case KernelKind::Wyvill:
            // k'(x) / x = -24/9 x^4 + 68/9 x^2 - 44/9
            return strength * (-(24.0 / 9.0) * x2 * x2 + (68.0 / 9.0) * x2 - 44.0 / 9.0) / R2;
        case KernelKind::Cubic: {
            // k'(x) / x = -6 (1 - x^2)^2
            const double u = 1.0 - x2;
            return strength * -6.0 * u * u / R2;
        }
        case KernelKind::Metaball: {
            if (x2 < 1.0 / 9.0) return strength * -6.0 / R2;  // k'(x) / x = -6
            const double x = std::sqrt(x2);                   // >= 1/3: no division by zero
            return strength * -3.0 * (1.0 - x) / (x * R2);    // k'(x) = -3 (1 - x)
        }
    }
    return 0.0;
}

Interval FieldKernel::interval(double dMin, double dMax) const {
    // Monotone in r: the extremes are at the ends of the distance range (which end is the
    // larger depends on the sign of the strength).
    const double a = value(dMin * dMin);
    const double b = value(dMax * dMax);
    return {std::min(a, b), std::max(a, b)};
}

}  // namespace blobflow
