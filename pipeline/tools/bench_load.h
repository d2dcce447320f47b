// `blobflow bench SCENE --load`: how long loading a scene takes, beside the loader's estimate of
// its work and the caps on it (README, "Limits"). tests/load_limits/ holds scenes at the caps.
#pragma once

#include <ostream>
#include <string>

namespace blobflow {

/// Loads the scene `runs` times (>= 1) and prints the fastest and slowest wall time, and the
/// work the loader counted against each cap. @throw ConfigError as loadScene.
void runLoadBench(const std::string& scenePath, int runs, std::ostream& out);

}  // namespace blobflow
