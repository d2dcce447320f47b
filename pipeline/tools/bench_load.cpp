#include "pipeline/tools/bench_load.h"

#include "pipeline/config/load_limits.h"
#include "pipeline/config/scene.h"
#include "pipeline/config/track_reader.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

namespace blobflow {

namespace {

/// printf of three numbers into a string.
std::string line(const char* format, double a, double b, double c = 0.0) {
    char buf[256];
    std::snprintf(buf, sizeof buf, format, a, b, c);
    return buf;
}

}  // namespace

void runLoadBench(const std::string& scenePath, int runs, std::ostream& out) {
    std::vector<double> seconds;
    Scene scene;
    for (int i = 0; i < std::max(1, runs); ++i) {
        const auto start = std::chrono::steady_clock::now();
        scene = loadScene(scenePath);
        seconds.push_back(
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    const auto [fastest, slowest] = std::minmax_element(seconds.begin(), seconds.end());
    const Scene::LoadWork& w = scene.loadWork;
    out << "load benchmark: " << scenePath << " (" << seconds.size() << " loads)\n";
    out << line("  load seconds     %.3f fastest, %.3f slowest\n", *fastest, *slowest);
    out << line("  frames           %.0f (%.0f sample times)\n",
                double(scene.frameEnd - scene.frameStart + 1), double(w.sampleTimes));
    out << line("  track work       %.3g of %.3g (%.0f %%)\n", w.trackWork,
                TrackReader::kMaxLoadWork, 100.0 * w.trackWork / TrackReader::kMaxLoadWork);
    out << line("  pose work        %.3g of %.3g (%.0f %%)\n", w.poseWork, kMaxPoseWork,
                100.0 * w.poseWork / kMaxPoseWork);
    out << line("  contact steps    %.0f of %.0f (%.0f %%)\n", w.contactSteps,
                ContactWork::kMaxSteps, 100.0 * w.contactSteps / ContactWork::kMaxSteps);
    out << line("  contact work     %.3g of %.3g (%.0f %%)\n", w.contactWork, ContactWork::kMaxWork,
                100.0 * w.contactWork / ContactWork::kMaxWork);
}

}  // namespace blobflow
