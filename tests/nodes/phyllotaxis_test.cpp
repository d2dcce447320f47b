// Collision-based spiral phyllotaxis: counts per cycle, the divergence angle, no overlaps,
// tangency after a collision, nested rings.
#include "nodes/creatures/phyllotaxis.h"
#include "core/value_error.h"

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include <cmath>

namespace blobflow {
namespace {

struct Pattern {
    std::vector<int> cycles;
    int total;
    double baseRadius;
};

class Phyllotaxis : public ::testing::TestWithParam<Pattern> {};

TEST_P(Phyllotaxis, PlacesThePatternWithoutOverlap) {
    PhyllotaxisSettings s;
    s.discRadius = 1.0;
    s.mouthRadius = 0.1;
    s.pattern = GetParam().cycles;
    s.baseRadius = {GetParam().baseRadius};
    const std::vector<TentacleBase> bases = placeTentacles(s);
    ASSERT_EQ(int(bases.size()), GetParam().total);
    std::vector<int> perCycle(s.pattern.size(), 0);
    std::vector<double> meanRadius(s.pattern.size(), 0.0);
    std::vector<double> ringStart;
    for (size_t i = 0; i < bases.size(); ++i) {
        const TentacleBase& b = bases[i];
        ++perCycle[b.cycle];
        const double rho = glm::length(b.position);
        meanRadius[b.cycle] += rho;
        EXPECT_LE(rho + b.radius, s.discRadius + 1e-12);
        EXPECT_GE(rho - b.radius, s.mouthRadius - 1e-12);
        // Consecutive bases are 137.5 degrees apart.
        if (i > 0) {
            const glm::dvec2 a = bases[i - 1].position, c = b.position;
            double turn =
                std::atan2(a.x * c.y - a.y * c.x, glm::dot(a, c)) * 180.0 / 3.14159265358979323846;
            if (turn < 0) turn += 360.0;
            EXPECT_NEAR(turn, 137.5, 1e-9);
        }
        // No overlap; a base moved in from the rim touches the one it hit.
        double nearest = 1e9;
        for (size_t j = 0; j < i; ++j) {
            const double gap =
                glm::length(b.position - bases[j].position) - b.radius - bases[j].radius;
            EXPECT_GE(gap, -1e-9);
            nearest = std::min(nearest, gap);
        }
        // A base either sits where its ring starts or was stopped, tangent, by a neighbour.
        ringStart.resize(s.pattern.size(), -1.0);
        if (ringStart[b.cycle] < 0) ringStart[b.cycle] = rho;
        const bool onRing = std::abs(rho - ringStart[b.cycle]) < 1e-12;
        if (!onRing) {
            EXPECT_NEAR(nearest, 0.0, 1e-9) << "base " << i << " was not stopped by a neighbour";
        }
    }
    for (size_t c = 0; c < s.pattern.size(); ++c) {
        EXPECT_EQ(perCycle[c], s.pattern[c]);
        meanRadius[c] /= perCycle[c];
    }
    // Outer cycles were placed first and sit further out on average.
    for (size_t c = 0; c + 1 < s.pattern.size(); ++c) EXPECT_LT(meanRadius[c], meanRadius[c + 1]);
}

INSTANTIATE_TEST_SUITE_P(PaperPatterns, Phyllotaxis,
                         ::testing::Values(Pattern{{4, 4, 8, 16}, 32, 0.07},
                                           Pattern{{6, 12, 18, 36}, 72, 0.04},
                                           Pattern{{6, 10, 16, 32}, 64, 0.045}));

TEST(PhyllotaxisErrors, FullDiscAndBadSettings) {
    PhyllotaxisSettings s;
    s.pattern = {50, 50, 50};
    s.baseRadius = {0.2};
    try {
        placeTentacles(s);
        FAIL();
    } catch (const ValueError& e) {
        EXPECT_NE(std::string(e.what()).find("of 150 bases"), std::string::npos) << e.what();
    }
    s.pattern = {4, 0};
    EXPECT_THROW(placeTentacles(s), ValueError);
    s.pattern = {4, 4};
    s.baseRadius = {0.1, 0.1, 0.1};
    EXPECT_THROW(placeTentacles(s), ValueError);
}

}  // namespace
}  // namespace blobflow
