#include "nodes/creatures/phyllotaxis.h"

#include "core/value_error.h"

#include <glm/geometric.hpp>

#include <cmath>
#include <string>

namespace blobflow {

std::vector<TentacleBase> placeTentacles(const PhyllotaxisSettings& s) {
    if (!(s.discRadius > 0.0)) throw ValueError("phyllotaxis: disc radius must be > 0");
    if (!(s.mouthRadius >= 0.0) || s.mouthRadius >= s.discRadius)
        throw ValueError("phyllotaxis: mouth radius must be in [0, disc radius)");
    if (s.pattern.empty()) throw ValueError("phyllotaxis: the cycle pattern is empty");
    for (int n : s.pattern)
        if (n < 1) throw ValueError("phyllotaxis: every cycle needs at least one tentacle");
    if (s.baseRadius.size() != 1 && s.baseRadius.size() != s.pattern.size())
        throw ValueError("phyllotaxis: give one base radius, or one per cycle (" +
                         std::to_string(s.pattern.size()) + ")");
    for (double r : s.baseRadius)
        if (!(r > 0.0)) throw ValueError("phyllotaxis: base radii must be > 0");

    const double kPi = 3.14159265358979323846;
    int total = 0;
    for (int n : s.pattern) total += n;
    std::vector<TentacleBase> placed;
    int order = 0;
    double ringStart = s.discRadius;  // outer edge of the next ring
    for (int cycle = int(s.pattern.size()) - 1; cycle >= 0; --cycle) {
        const double r = s.baseRadius.size() == 1 ? s.baseRadius[0] : s.baseRadius[cycle];
        double innermost = ringStart;
        for (int i = 0; i < s.pattern[cycle]; ++i, ++order) {
            const double angle = order * s.divergenceDegrees;
            const glm::dvec2 u(std::cos(angle * kPi / 180.0), std::sin(angle * kPi / 180.0));
            double rho = ringStart - r;
            // Move inward while the base overlaps another: each step goes to the inner point
            // where it is tangent to the base it overlaps. Radii only decrease, so this ends.
            for (bool moved = true; moved;) {
                moved = false;
                for (const TentacleBase& q : placed) {
                    const double d = r + q.radius;
                    const double b = glm::dot(u, q.position);
                    const double disc = b * b - glm::dot(q.position, q.position) + d * d;
                    if (disc <= 0.0) continue;  // the radial line never comes that close
                    const double inner = b - std::sqrt(disc), outer = b + std::sqrt(disc);
                    if (rho > inner + 1e-12 && rho < outer - 1e-12) {
                        rho = inner;
                        moved = true;
                    }
                }
            }
            if (rho < s.mouthRadius + r) {
                throw ValueError("phyllotaxis: the oral disc is full after " +
                                 std::to_string(placed.size()) + " of " + std::to_string(total) +
                                 " bases: enlarge the disc or make the tentacles thinner");
            }
            TentacleBase t;
            t.position = rho * u;
            t.radius = r;
            t.cycle = cycle;
            t.order = order;
            t.angleDegrees = angle;
            placed.push_back(t);
            innermost = std::min(innermost, rho - r);
        }
        ringStart = innermost;  // the next cycle's ring starts inside this one
    }
    return placed;
}

}  // namespace blobflow
