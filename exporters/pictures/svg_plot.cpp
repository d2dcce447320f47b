#include "exporters/pictures/svg_plot.h"

#include "core/atomic_file.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace blobflow {

namespace {

std::string escapeXml(const std::string& s) {
    std::string r;
    for (char c : s) {
        switch (c) {
            case '<':
                r += "&lt;";
                break;
            case '>':
                r += "&gt;";
                break;
            case '&':
                r += "&amp;";
                break;
            case '"':
                r += "&quot;";
                break;
            default:
                r += c;
        }
    }
    return r;
}

std::string fmt(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", std::abs(v) < 1e-12 ? 0.0 : v);
    return buf;
}

// A colour-blind-safe palette (Okabe-Ito).
const char* const kColours[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                "#E69F00", "#56B4E9", "#F0E442", "#000000"};

}  // namespace

std::vector<double> niceTicks(double lo, double hi, int count) {
    if (!(hi > lo)) return {lo};
    const double raw = (hi - lo) / std::max(count, 1);
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    double step = mag;
    for (double m : {1.0, 2.0, 5.0, 10.0})
        if (m * mag >= raw) {
            step = m * mag;
            break;
        }
    std::vector<double> ticks;
    for (double t = std::ceil(lo / step) * step; t <= hi + 1e-9 * step; t += step)
        ticks.push_back(t);
    return ticks;
}

namespace {

/// Appends one 800 x 450 chart, its top at y = `offset`, wrapped in a translated group.
void appendPanel(std::string& svg, const Plot& plot, double offset) {
    for (const PlotSeries& s : plot.series)
        if (s.y.size() != plot.x.size())
            throw std::invalid_argument("plot series \"" + s.name + "\" has " +
                                        std::to_string(s.y.size()) + " values for " +
                                        std::to_string(plot.x.size()) + " x values");
    const double W = 800, H = 450, left = 70, right = 160, top = 40, bottom = 50;
    double xlo = std::numeric_limits<double>::infinity(), xhi = -xlo, ylo = xlo, yhi = -xlo;
    for (double x : plot.x) xlo = std::min(xlo, x), xhi = std::max(xhi, x);
    for (const PlotSeries& s : plot.series)
        for (double y : s.y)
            if (std::isfinite(y)) ylo = std::min(ylo, y), yhi = std::max(yhi, y);
    if (!(xhi > xlo)) xlo -= 0.5, xhi += 0.5;
    if (!(yhi > ylo)) {
        const double pad = std::isfinite(ylo) ? std::max(std::abs(ylo) * 0.1, 0.5) : 1.0;
        ylo = std::isfinite(ylo) ? ylo - pad : -1.0;
        yhi = std::isfinite(yhi) ? yhi + pad : 1.0;
    }
    const double pw = W - left - right, ph = H - top - bottom;
    auto px = [&](double x) { return left + (x - xlo) / (xhi - xlo) * pw; };
    auto py = [&](double y) { return top + (1.0 - (y - ylo) / (yhi - ylo)) * ph; };

    svg += "<g transform=\"translate(0," + fmt(offset) + ")\">\n";
    svg += "<text x=\"" + fmt(W / 2) + "\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">" +
           escapeXml(plot.title) + "</text>\n";
    for (double t : niceTicks(xlo, xhi, 8)) {
        svg += "<line x1=\"" + fmt(px(t)) + "\" y1=\"" + fmt(top) + "\" x2=\"" + fmt(px(t)) +
               "\" y2=\"" + fmt(top + ph) + "\" stroke=\"#e0e0e0\"/>\n";
        svg += "<text x=\"" + fmt(px(t)) + "\" y=\"" + fmt(top + ph + 16) +
               "\" text-anchor=\"middle\">" + fmt(t) + "</text>\n";
    }
    for (double t : niceTicks(ylo, yhi, 6)) {
        svg += "<line x1=\"" + fmt(left) + "\" y1=\"" + fmt(py(t)) + "\" x2=\"" + fmt(left + pw) +
               "\" y2=\"" + fmt(py(t)) + "\" stroke=\"#e0e0e0\"/>\n";
        svg += "<text x=\"" + fmt(left - 6) + "\" y=\"" + fmt(py(t) + 4) +
               "\" text-anchor=\"end\">" + fmt(t) + "</text>\n";
    }
    svg += "<rect x=\"" + fmt(left) + "\" y=\"" + fmt(top) + "\" width=\"" + fmt(pw) +
           "\" height=\"" + fmt(ph) + "\" fill=\"none\" stroke=\"#444\"/>\n";
    svg += "<text x=\"" + fmt(left + pw / 2) + "\" y=\"" + fmt(H - 10) +
           "\" text-anchor=\"middle\">" + escapeXml(plot.xLabel) + "</text>\n";
    svg += "<text transform=\"translate(16," + fmt(top + ph / 2) +
           ") rotate(-90)\" text-anchor=\"middle\">" + escapeXml(plot.yLabel) + "</text>\n";
    for (size_t i = 0; i < plot.series.size(); ++i) {
        const PlotSeries& s = plot.series[i];
        const char* colour = kColours[i % 8];
        svg += "<polyline fill=\"none\" stroke=\"" + std::string(colour) +
               "\" stroke-width=\"2\" points=\"";
        for (size_t k = 0; k < plot.x.size(); ++k)
            if (std::isfinite(s.y[k])) svg += fmt(px(plot.x[k])) + "," + fmt(py(s.y[k])) + " ";
        svg += "\"/>\n";
        const double ly = top + 10 + 18 * double(i);
        svg += "<line x1=\"" + fmt(left + pw + 12) + "\" y1=\"" + fmt(ly) + "\" x2=\"" +
               fmt(left + pw + 32) + "\" y2=\"" + fmt(ly) + "\" stroke=\"" + colour +
               "\" stroke-width=\"2\"/>\n";
        svg += "<text x=\"" + fmt(left + pw + 38) + "\" y=\"" + fmt(ly + 4) + "\">" +
               escapeXml(s.name) + "</text>\n";
    }
    svg += "</g>\n";
}

}  // namespace

void writeSvgPlot(const std::string& path, const Plot& plot) { writeSvgPlots(path, {plot}); }

void writeSvgPlots(const std::string& path, const std::vector<Plot>& plots) {
    if (plots.empty()) throw std::invalid_argument("writeSvgPlots: no charts to draw");
    const double W = 800, H = 450 * double(plots.size());
    std::string svg = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
    svg += "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" + fmt(W) +
           "\" height=\"" + fmt(H) + "\" viewBox=\"0 0 " + fmt(W) + " " + fmt(H) +
           "\" font-family=\"sans-serif\" font-size=\"12\">\n";
    svg += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    for (size_t i = 0; i < plots.size(); ++i) appendPanel(svg, plots[i], 450.0 * double(i));
    svg += "</svg>\n";
    writeFileAtomically(path, svg);
}

}  // namespace blobflow
