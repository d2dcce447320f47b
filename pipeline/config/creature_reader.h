// The creature part of a scene file: the anemone and the sea star, made by their generators from
// the scene's "anemone" and "starfish" sections (each may start from a species preset file), and
// the anemone's escape response ("response"), simulated once over the scene's time range.
#pragma once

#include "core/field.h"
#include "core/json_reader.h"
#include "nodes/creatures/creature_scene.h"

#include <memory>
#include <string>
#include <vector>

namespace blobflow {

class DiagnosticSink;
class TrackReader;

/// A creature section ("/anemone", "/anemone/body", ...) and its fields, as the readers read
/// them (creature_reader.cpp) and `blobflow nodes` lists them.
struct CreatureSection {
    std::string pointer;
    std::string doc;
    std::vector<const Field*> fields;
};

/// Every creature section, in reading order.
std::vector<const CreatureSection*> creatureSections();

/// Reads "anemone", "starfish" and "response" from the scene's root object (relative preset
/// paths resolve against the scene file's folder) and simulates the response over [t0, t1].
/// Problems go to the sink with their pointers; returns null if there were any.
std::shared_ptr<CreatureScene> readCreatures(const Json& root, const std::string& sceneFile,
                                             TrackReader& tracks, DiagnosticSink& sink, double t0,
                                             double t1, double fps);

}  // namespace blobflow
