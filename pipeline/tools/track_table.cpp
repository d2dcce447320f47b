#include "pipeline/tools/track_table.h"

#include "core/config_error.h"
#include "exporters/pictures/svg_plot.h"

#include <cstdio>

namespace blobflow {

TrackTable sampleTrack(const Scene& scene, const std::string& pointer,
                       const std::vector<int>& frames) {
    const auto it = scene.tracks.find(pointer);
    if (it == scene.tracks.end()) {
        // Suggest the pointers that share the longest prefix with what was asked.
        std::string hint;
        size_t best = 0;
        for (const auto& [p, t] : scene.tracks) {
            size_t common = 0;
            while (common < p.size() && common < pointer.size() && p[common] == pointer[common])
                ++common;
            if (common > best) best = common, hint.clear();
            if (common == best && hint.size() < 300) hint += (hint.empty() ? "" : ", ") + p;
        }
        Diagnostic d;
        d.file = scene.sourcePath;
        d.pointer = pointer;
        d.message = "no animatable parameter or named track here" +
                    (hint.empty() ? std::string() : " (closest: " + hint + ")");
        throw ConfigError({d});
    }
    const AnyTrack& track = it->second;
    TrackTable table;
    table.pointer = pointer;
    if (track.scalar)
        table.columns = {"value"};
    else if (track.vec3)
        table.columns = {"x", "y", "z"};
    else
        for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 4; ++c)
                table.columns.push_back("m" + std::to_string(r) + std::to_string(c));
    for (int f : frames) {
        const double t = scene.timeOfFrame(f);
        table.frames.push_back(f);
        table.times.push_back(t);
        if (track.scalar) {
            table.values.push_back({track.scalar->at(t)});
        } else if (track.vec3) {
            const Vec3 v = track.vec3->at(t);
            table.values.push_back({v.x, v.y, v.z});
        } else {
            const Mat4 m = track.matrix->at(t);
            std::vector<double> row;
            for (int r = 0; r < 4; ++r)
                for (int c = 0; c < 4; ++c) row.push_back(m[c][r]);
            table.values.push_back(row);
        }
    }
    return table;
}

namespace {

/// The table's rows, one a line: the frame and the time by `frameAndTime` (printf, an int and a
/// double), then each value by `value` (printf, a double).
std::string formatRows(const TrackTable& t, const char* frameAndTime, const char* value) {
    std::string out;
    char buf[64];
    for (size_t i = 0; i < t.frames.size(); ++i) {
        std::snprintf(buf, sizeof buf, frameAndTime, t.frames[i], t.times[i]);
        out += buf;
        for (double v : t.values[i]) {
            std::snprintf(buf, sizeof buf, value, v);
            out += buf;
        }
        out += "\n";
    }
    return out;
}

}  // namespace

std::string formatTrackTable(const TrackTable& t) {
    std::string out;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%6s %10s", "frame", "time_s");
    out += buf;
    for (const std::string& c : t.columns) {
        std::snprintf(buf, sizeof buf, " %12s", c.c_str());
        out += buf;
    }
    out += "\n";
    return out + formatRows(t, "%6d %10.5g", " %12.6g");
}

std::string formatTrackCsv(const TrackTable& t) {
    std::string out = "frame,time_s";
    for (const std::string& c : t.columns) out += "," + c;
    out += "\n";
    return out + formatRows(t, "%d,%.17g", ",%.17g");
}

void plotTrackTable(const TrackTable& t, const std::string& path) {
    Plot plot;
    plot.title = t.pointer;
    plot.xLabel = "time (s)";
    plot.yLabel = "value";
    plot.x = t.times;
    for (size_t c = 0; c < t.columns.size(); ++c) {
        PlotSeries s;
        s.name = t.columns[c];
        for (const auto& row : t.values) s.y.push_back(row[c]);
        plot.series.push_back(std::move(s));
    }
    writeSvgPlot(path, plot);
}

}  // namespace blobflow
