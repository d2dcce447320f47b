// A scene's labelled parts, posed: what the level-set stage's creature grid is built from
// (pipeline/stages/creature_labels.h). Here, above the config and the stages, so that the stages
// need not see a Scene.
#pragma once

#include "core/translucency.h"
#include "pipeline/stages/creature_labels.h"

#include <map>
#include <string>
#include <vector>

namespace blobflow {

struct Scene;

/// The parts of a scene with creatures, posed at a time (seconds): "anemone" and "starfish"
/// (those the scene has), then "tree" when it has a tree as well. Empty for a scene without
/// creatures (its surface is one part, unlabelled).
/// @throw ValueError when a track drives a parameter out of range (as Scene::pose).
std::vector<ScenePart> posedParts(const Scene& scene, double timeSeconds);

/// The names of posedParts, in the same order, without posing anything.
std::vector<std::string> scenePartNames(const Scene& scene);

/// The translucent parts of a scene (by scenePartNames' names) and their translucency: the
/// creatures' tissue as their species set it. Parts not listed are opaque.
std::map<std::string, Translucency> scenePartTranslucency(const Scene& scene);

}  // namespace blobflow
