// The anemone and the star coming closer, 3 frames at coarse voxels: the quickest scene of both
// creatures, for the tests that read a run's files with outside tools.
#pragma once

#include <string>

namespace blobflow::test {

/// The scene's text, with `settings` (JSON members, each followed by a comma) added at its top.
inline std::string pairScene(const std::string& settings) {
    const std::string presets = std::string(BLOBFLOW_SOURCE_DIR) + "/configs/presets/";
    return R"({
      "name": "pair", "fps": 4, "frames": {"start": 1, "end": 3}, "voxel_size": 0.004,
      "subdivide": {"levels": 0}, )" +
           settings + R"(
      "anemone": {"preset": ")" +
           presets + R"(stomphia_coccinea.json"},
      "starfish": {"preset": ")" +
           presets + R"(dermasterias_imbricata.json",
                   "path": {"track": "linear", "keys": [[0, [0.2, 0, 0.06]], [0.5, [0.128, 0, 0]]]}}
    })";
}

}  // namespace blobflow::test
