#include "pipeline/config/load_limits.h"

#include <algorithm>
#include <cstdio>
#include <numeric>

namespace blobflow {

int ContactWork::tentacles() const {
    return std::accumulate(tentaclePattern.begin(), tentaclePattern.end(), 0);
}

double ContactWork::work(double stepSeconds) const {
    return steps(stepSeconds) * std::max(1, tentacles()) * (arms + 1.0);
}

double ContactWork::smallestStep() const {
    const double perStep = std::max(1, tentacles()) * (arms + 1.0);
    const double steps = std::min(kMaxSteps, kMaxWork / perStep);
    // steps - 1 intervals; the search's first step is at the span's start.
    return steps > 1.0 ? spanSeconds / (steps - 1.0) : spanSeconds;
}

std::optional<std::string> ContactWork::problem(double stepSeconds) const {
    const double s = steps(stepSeconds), w = work(stepSeconds);
    if (s <= kMaxSteps && w <= kMaxWork) return std::nullopt;
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "the contact search would take %.0f steps of %g s over %g s with %d tentacles "
                  "and %d arms (work %.3g), more than the limits of %.0f steps and work %.3g: "
                  "expected a contact_step >= %g s, or fewer frames",
                  s, stepSeconds, spanSeconds, tentacles(), arms, w, kMaxSteps, kMaxWork,
                  smallestStep());
    return std::string(buf);
}

}  // namespace blobflow
