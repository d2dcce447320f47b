// Line charts as SVG: animation curves (`blobflow tracks --plot`) and per-frame reports.
#pragma once

#include <string>
#include <vector>

namespace blobflow {

/// One line of a chart.
struct PlotSeries {
    std::string name;
    std::vector<double> y;  ///< one value per x of the chart
};

/// A chart: shared x values, any number of series, axes with round ticks.
struct Plot {
    std::string title;
    std::string xLabel;
    std::string yLabel;
    std::vector<double> x;
    std::vector<PlotSeries> series;
};

/// Writes the chart as a standalone SVG 1.1 file (800 x 450), atomically.
/// @throw std::invalid_argument if a series' length differs from x's; IoError on failure.
void writeSvgPlot(const std::string& path, const Plot& plot);

/// Writes several charts stacked top to bottom in one SVG 1.1 file (800 x 450 each), atomically.
/// @throw std::invalid_argument for no charts or a series whose length differs from its x's;
///        IoError on failure.
void writeSvgPlots(const std::string& path, const std::vector<Plot>& plots);

/// Round tick values covering [lo, hi], about `count` of them (1, 2 or 5 times a power of ten).
std::vector<double> niceTicks(double lo, double hi, int count);

}  // namespace blobflow
