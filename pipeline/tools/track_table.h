// `blobflow tracks`: one parameter's values over the frames of a scene, without running the
// pipeline.
#pragma once

#include "pipeline/config/scene.h"

#include <string>
#include <vector>

namespace blobflow {

/// A parameter sampled at each frame: columns (value, or x/y/z, or m00..m33 row by row) and
/// one row per frame.
struct TrackTable {
    std::string pointer;
    std::vector<std::string> columns;
    std::vector<int> frames;
    std::vector<double> times;                ///< seconds
    std::vector<std::vector<double>> values;  ///< values[row][column]
};

/// Samples the track at `pointer` (a parameter, /tree/..., or a named track, /tracks/NAME) at
/// each of the frames. @throw ConfigError naming the pointer (and the closest known ones) if
/// the scene has no track there.
TrackTable sampleTrack(const Scene& scene, const std::string& pointer,
                       const std::vector<int>& frames);

/// Aligned text table with a header row.
std::string formatTrackTable(const TrackTable& table);
/// CSV with a header row: frame,time_s,COLUMNS...
std::string formatTrackCsv(const TrackTable& table);
/// Writes an SVG chart of every column over time.
void plotTrackTable(const TrackTable& table, const std::string& path);

}  // namespace blobflow
