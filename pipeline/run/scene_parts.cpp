#include "pipeline/run/scene_parts.h"

#include "nodes/creatures/creature_scene.h"
#include "pipeline/config/scene.h"

namespace blobflow {

std::vector<ScenePart> posedParts(const Scene& scene, double timeSeconds) {
    std::vector<ScenePart> parts;
    if (!scene.creatures) return parts;
    const CreatureScene& c = *scene.creatures;
    if (c.anemone) parts.push_back({"anemone", c.anemone->model(c.anemonePose(timeSeconds)).node});
    if (c.starfish)
        parts.push_back({"starfish", c.starfish->model(c.starfishPose(timeSeconds)).node});
    if (scene.root.type) parts.push_back({"tree", scene.root.pose(timeSeconds)});
    return parts;
}

std::map<std::string, Translucency> scenePartTranslucency(const Scene& scene) {
    std::map<std::string, Translucency> out;
    if (!scene.creatures) return out;
    const CreatureScene& c = *scene.creatures;
    if (c.anemone && c.anemone->species().translucency.translucent())
        out["anemone"] = c.anemone->species().translucency;
    if (c.starfish && c.starfish->species().translucency.translucent())
        out["starfish"] = c.starfish->species().translucency;
    return out;
}

std::vector<std::string> scenePartNames(const Scene& scene) {
    std::vector<std::string> names;
    if (!scene.creatures) return names;
    if (scene.creatures->anemone) names.push_back("anemone");
    if (scene.creatures->starfish) names.push_back("starfish");
    if (scene.root.type) names.push_back("tree");
    return names;
}

}  // namespace blobflow
