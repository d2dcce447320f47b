// Caps on the work a scene makes the loader do before the first frame (README, "Limits"): the
// escape response's contact search, here; the tracks' sampling is capped by TrackReader.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace blobflow {

/// The contact search of the escape response: it steps over the scene's time span and at each
/// step tests every tentacle of the anemone against every arm of the star.
struct ContactWork {
    /// Most steps of the search.
    static constexpr double kMaxSteps = 20000;
    /// Most work: steps x tentacles x (arms + 1).
    static constexpr double kMaxWork = 2e5;

    double spanSeconds = 0.0;          ///< the scene's time range, start to end frame
    std::vector<int> tentaclePattern;  ///< the anemone's tentacles per cycle
    int arms = 0;                      ///< the star's arms

    int tentacles() const;
    /// Steps of the search at `step` seconds.
    double steps(double stepSeconds) const { return spanSeconds / stepSeconds + 1.0; }
    /// Work units (see kMaxWork) at `step` seconds.
    double work(double stepSeconds) const;
    /// The smallest step within both caps, seconds.
    double smallestStep() const;
    /// Why `step` is too small for the caps, or nothing.
    std::optional<std::string> problem(double stepSeconds) const;
};

}  // namespace blobflow
