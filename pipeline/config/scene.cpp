#include "pipeline/config/scene.h"

#include "core/atomic_file.h"
#include "core/field.h"
#include "core/io_error.h"
#include "core/json_reader.h"
#include "core/value_error.h"
#include "nodes/operators/blends.h"
#include "nodes/operators/operators.h"
#include "pipeline/config/creature_reader.h"
#include "pipeline/config/track_reader.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <functional>
#include <iterator>

namespace blobflow {

namespace {

/// A blend graph: [[a, b], ...], each end a child's index or the "name" of one of the children.
bool readLinks(const Json& v, const std::string& pointer, const Json* children,
               DiagnosticSink& sink, std::vector<std::pair<size_t, size_t>>& out) {
    const size_t count = children && children->is_array() ? children->size() : 0;
    std::vector<std::string> names(count);
    for (size_t i = 0; i < count; ++i) {
        const Json& c = (*children)[i];
        if (c.is_object() && c.contains("name") && c["name"].is_string()) names[i] = c["name"];
    }
    if (!v.is_array()) {
        sink.error(pointer,
                   "expected an array of [child, child] links, got " + describeJsonType(v));
        return false;
    }
    bool ok = true;
    for (size_t i = 0; i < v.size(); ++i) {
        const std::string lp = pointer + "/" + std::to_string(i);
        if (!v[i].is_array() || v[i].size() != 2) {
            sink.error(lp, "expected a link [child, child], got " + describeJsonType(v[i]));
            ok = false;
            continue;
        }
        size_t ends[2] = {0, 0};
        bool found = true;
        for (int e = 0; e < 2; ++e) {
            const Json& end = v[i][e];
            const std::string ep = lp + "/" + std::to_string(e);
            const auto named = end.is_string()
                                   ? std::find(names.begin(), names.end(), end.get<std::string>())
                                   : names.end();
            if (end.is_number_integer() && end.get<long long>() >= 0 &&
                size_t(end.get<long long>()) < count) {
                ends[e] = size_t(end.get<long long>());
            } else if (named != names.end()) {
                ends[e] = size_t(named - names.begin());
            } else {
                std::string known;
                for (size_t k = 0; k < count; ++k)
                    known += (k ? ", " : "") + std::to_string(k) +
                             (names[k].empty() ? "" : " \"" + names[k] + "\"");
                sink.error(ep, "names no child of this node: got " + describeJsonType(end) +
                                   ", expected one of " + (known.empty() ? "(none)" : known));
                found = false;
            }
        }
        if (!found) {
            ok = false;
            continue;
        }
        if (ends[0] == ends[1]) {
            sink.error(lp, "links a child to itself");
            ok = false;
            continue;
        }
        out.emplace_back(ends[0], ends[1]);
    }
    // Repeated links and cycles (every link read, so out's indices are the file's).
    if (ok)
        if (auto e = blendGraphError(count, out)) {
            sink.error(pointer + "/" + std::to_string(e->link), e->message);
            ok = false;
        }
    return ok;
}

/// Deeper trees are refused: posing and evaluation recurse once per level.
constexpr int kMaxNodeDepth = 256;

// A node's own keys and its material's, declared as its parameters are (core/field.h).
using T = FieldType;
using N = FieldNeed;
const Field kNodeType{"type", T::Text, N::Required, "the node's type"};
const Field kNodeName{"name", T::Text, N::Optional, "a label, for people reading the file"};
const Field kNodeMaterial{"material", T::Object, N::Optional, "the node's material", "", {}, {}, {},
                          {},         {},        "material"};
const Field kNodeChildren{"children", T::Objects, N::Optional, "the child nodes"};
const Field* const kNodeKeys[] = {&kNodeType, &kNodeName, &kNodeMaterial, &kNodeChildren};
const Field kMaterialColor{"color", T::Vec3, N::Optional, "linear RGB, each in [0, 1]"};
const Field kMaterialRoughness{"roughness", T::Scalar, N::Optional, "in [0, 1]"};
const Field* const kMaterialKeys[] = {&kMaterialColor, &kMaterialRoughness};

/// readNode's first step: the node's "type", checked against the registry; null after
/// reporting.
const NodeType* readNodeType(FieldReader& reader, const Json& v, const NodeRegistry& registry,
                             DiagnosticSink& sink) {
    if (!v.is_object()) return nullptr;
    const auto typeName = reader.string(kNodeType);
    if (!typeName) return nullptr;
    const NodeType* type = registry.find(*typeName);
    if (!type) {
        std::string known;
        for (const NodeType* t : registry.types()) known += (known.empty() ? "" : ", ") + t->name;
        sink.error(reader.pointerOf(kNodeType),
                   "unknown node type \"" + *typeName + "\" (known: " + known + ")");
        return nullptr;
    }
    return type;
}

/// A node's "material": its colour and roughness tracks, each a fraction wherever the scene
/// samples it (null after reporting).
void readNodeMaterial(FieldReader& reader, TrackReader& tracks, DiagnosticSink& sink,
                      NodeTemplate& out) {
    const Json* material = reader.object(kNodeMaterial);
    if (!material) return;
    FieldReader mr(*material, reader.pointerOf(kNodeMaterial), sink, kMaterialKeys);
    const Json* color = mr.get(kMaterialColor);
    const Json* roughness = mr.get(kMaterialRoughness);
    mr.finish();
    out.materialColor = color ? tracks.vec3(*color, mr.pointerOf(kMaterialColor))
                              : std::make_shared<ConstantTrack<Vec3>>(Vec3(0.8));
    out.materialRoughness = roughness ? tracks.scalar(*roughness, mr.pointerOf(kMaterialRoughness))
                                      : std::make_shared<ConstantTrack<double>>(0.5);
    // Linear RGB and roughness are fractions, wherever the scene samples them.
    if (color && out.materialColor &&
        !tracks.checkUnitRange(out.materialColor, mr.pointerOf(kMaterialColor)))
        out.materialColor = nullptr;
    if (roughness && out.materialRoughness &&
        !tracks.checkUnitRange(out.materialRoughness, mr.pointerOf(kMaterialRoughness)))
        out.materialRoughness = nullptr;
}

/// A parameter left out: its default, as a constant track listed under its pointer for
/// `blobflow tracks` (none for links).
ParamBinding defaultBinding(const Field& spec, const std::string& pp, TrackReader& tracks) {
    ParamBinding binding;
    if (spec.type == FieldType::Links) return binding;
    if (spec.type == FieldType::Scalar)
        binding.scalar = std::make_shared<ConstantTrack<double>>(spec.defaultNumber);
    else if (spec.type == FieldType::Vec3)
        binding.vec3 = std::make_shared<ConstantTrack<Vec3>>(spec.defaultVector);
    else if (spec.type == FieldType::Matrix)
        binding.matrix = std::make_shared<ConstantTrack<Mat4>>(Mat4(1.0));
    else
        binding.choice = spec.def;
    if (spec.type != FieldType::Choice)
        tracks.record(pp, AnyTrack{binding.scalar, binding.vec3, binding.matrix});
    return binding;
}

/// A parameter given in the file (`pv` at `pp`), read by its kind into `binding`; false after
/// reporting.
bool readParam(const Field& spec, const Json& pv, const std::string& pp, const Json* children,
               TrackReader& tracks, DiagnosticSink& sink, ParamBinding& binding) {
    switch (spec.type) {
        case FieldType::Links:
            return readLinks(pv, pp, children, sink, binding.links);
        case FieldType::Choice: {
            const auto known = std::find(spec.choices.begin(), spec.choices.end(),
                                         pv.is_string() ? pv.get<std::string>() : "");
            if (known != spec.choices.end()) {
                binding.choice = *known;
                return true;
            }
            std::string list;
            for (const std::string& c : spec.choices)
                list += (list.empty() ? "\"" : ", \"") + c + "\"";
            sink.error(pp, "expected one of " + list + ", got " + describeJsonType(pv));
            return false;
        }
        case FieldType::Scalar:
            binding.scalar = tracks.scalar(pv, pp, spec.range());
            return bool(binding.scalar);
        case FieldType::Vec3:
            binding.vec3 = tracks.vec3(pv, pp);
            return bool(binding.vec3);
        case FieldType::Matrix:
            binding.matrix = tracks.matrix(pv, pp);
            return bool(binding.matrix);
        default:  // a node type's parameters are of the five types above (param::)
            break;
    }
    return false;
}

/// Every parameter of the node's type, given or at its default; false after reporting.
bool readParams(FieldReader& reader, const NodeType& type, TrackReader& tracks,
                DiagnosticSink& sink, NodeTemplate& out) {
    bool ok = true;
    for (const Field& spec : type.params) {
        const Json* pv = reader.get(spec);
        const std::string pp = reader.pointerOf(spec);
        if (!pv && spec.required()) {
            sink.error(pp, "required parameter of a " + type.name + " node is missing");
            ok = false;
            continue;
        }
        ParamBinding binding;
        if (!pv)
            binding = defaultBinding(spec, pp, tracks);
        else if (!readParam(spec, *pv, pp, reader.get(kNodeChildren), tracks, sink, binding))
            ok = false;
        out.params[spec.name] = std::move(binding);
    }
    return ok;
}

bool readNode(const Json& v, const std::string& pointer, const NodeRegistry& registry,
              TrackReader& tracks, DiagnosticSink& sink, NodeTemplate& out, int depth = 0);

/// The node's "children", as many as its type takes, each read as a node; false after
/// reporting.
bool readChildren(FieldReader& reader, const std::string& pointer, const NodeType& type,
                  const NodeRegistry& registry, TrackReader& tracks, DiagnosticSink& sink,
                  NodeTemplate& out, int depth) {
    bool ok = true;
    const Json* children = reader.get(kNodeChildren);
    const std::string cp = reader.pointerOf(kNodeChildren);
    const size_t count = children && children->is_array() ? children->size() : 0;
    if (children && !children->is_array()) {
        sink.error(cp, "expected an array of nodes, got " + describeJsonType(*children));
        ok = false;
    } else if (static_cast<int>(count) < type.minChildren ||
               (type.maxChildren >= 0 && static_cast<int>(count) > type.maxChildren)) {
        std::string expected =
            type.maxChildren < 0 ? "at least " + std::to_string(type.minChildren)
            : type.minChildren == type.maxChildren
                ? "exactly " + std::to_string(type.minChildren)
                : std::to_string(type.minChildren) + " to " + std::to_string(type.maxChildren);
        sink.error(children ? cp : pointer, "a " + type.name + " node takes " + expected +
                                                " children, got " + std::to_string(count));
        ok = false;
    }
    for (size_t i = 0; i < count; ++i) {
        NodeTemplate child;
        if (readNode((*children)[i], cp + "/" + std::to_string(i), registry, tracks, sink, child,
                     depth + 1))
            out.children.push_back(std::move(child));
        else
            ok = false;
    }
    return ok;
}

/// A node of the tree and, recursively, its children. False after reporting.
bool readNode(const Json& v, const std::string& pointer, const NodeRegistry& registry,
              TrackReader& tracks, DiagnosticSink& sink, NodeTemplate& out, int depth) {
    if (depth > kMaxNodeDepth) {
        sink.error(pointer,
                   "nodes are nested deeper than " + std::to_string(kMaxNodeDepth) + " levels");
        return false;
    }
    FieldReader reader(v, pointer, sink, kNodeKeys);
    const NodeType* type = readNodeType(reader, v, registry, sink);
    if (!type) return false;
    for (const Field& param : type->params) reader.allow(param);
    out.type = type;
    out.path = pointer;
    reader.string(kNodeName);
    readNodeMaterial(reader, tracks, sink, out);
    bool ok = readParams(reader, *type, tracks, sink, out);
    ok = readChildren(reader, pointer, *type, registry, tracks, sink, out, depth) && ok;
    reader.finish();
    return ok;
}

}  // namespace

std::optional<std::string> outputNameProblem(const std::string& name) {
    std::string shown;  // the name as a JSON string, control characters escaped
    try {
        shown = Json(name).dump();
    } catch (const Json::exception&) {
        shown = "(not UTF-8)";
    }
    const std::string expected =
        "expected an output name of 1 to " + std::to_string(kMaxOutputNameLength) +
        " characters A-Z a-z 0-9 _ - ., starting with a letter, digit or _ (it prefixes every "
        "output file, on Linux, macOS and Windows alike), got " +
        shown;
    if (name.empty() || name.size() > kMaxOutputNameLength) return expected;
    for (char c : name)
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.')
            return expected;
    // "-x" reads as an option, "." and ".." are folders, ".x" is hidden; Windows drops a final dot.
    if (name.front() == '-' || name.front() == '.' || name.back() == '.') return expected;
    // Windows reserves these device names, with any extension (CON.0001.vdb too).
    std::string stem = name.substr(0, name.find('.'));
    for (char& c : stem) c = char(std::toupper(static_cast<unsigned char>(c)));
    static const char* const reserved[] = {"CON", "PRN", "AUX", "NUL"};
    const bool numbered = stem.size() == 4 &&
                          (stem.rfind("COM", 0) == 0 || stem.rfind("LPT", 0) == 0) &&
                          stem[3] >= '0' && stem[3] <= '9';
    if (numbered || std::find(std::begin(reserved), std::end(reserved), stem) != std::end(reserved))
        return "expected an output name that is not a device name on Windows (CON, PRN, AUX, NUL, "
               "COM0-9, LPT0-9), got " +
               shown;
    return std::nullopt;
}

std::string contentHash(const std::string& bytes) {
    ContentHash h;
    h.add(bytes.data(), bytes.size());
    return h.hex();
}

namespace {

/// parseScene's steps, in the order the file's problems are reported.

/// "name", "fps" and "frames".
void readNameAndFrames(JsonObjectReader& root, DiagnosticSink& sink, Scene& scene) {
    if (auto name = root.string("name", true)) {
        if (auto problem = outputNameProblem(*name))
            sink.error("/name", *problem);
        else
            scene.name = *name;
    }
    if (auto fps = root.number("fps", false, 0.0, kMaxFps)) scene.fps = *fps;
    if (const Json* frames = root.object("frames", true)) {
        JsonObjectReader fr(*frames, "/frames", sink);
        // Frame numbers fit the file names' padding well before int's range.
        const auto start = fr.integer("start", true, 0, 9999999);
        const auto end = fr.integer("end", true, 0, 9999999);
        fr.finish();
        if (start) scene.frameStart = static_cast<int>(*start);
        if (end) scene.frameEnd = static_cast<int>(*end);
        if (start && end && *end < *start)
            sink.error("/frames/end", "expected an end frame >= the start frame " +
                                          std::to_string(*start) + ", got " + std::to_string(*end));
        else if (start && end && *end - *start >= kMaxFrames)
            sink.error("/frames/end",
                       "expected at most " + std::to_string(kMaxFrames) +
                           " frames (an end frame <= " + std::to_string(*start + kMaxFrames - 1) +
                           "), got " + std::to_string(*end - *start + 1));
    }
}

/// What the stages take from the scene: "voxel_size", "levelset", "mesh", "subdivide",
/// "default_quality" and "preview".
void readStageSettings(JsonObjectReader& root, DiagnosticSink& sink, Scene& scene) {
    if (auto v = root.number("voxel_size", true, 0.0)) scene.voxelSize = *v;
    if (const Json* ls = root.object("levelset", false)) {
        JsonObjectReader r(*ls, "/levelset", sink);
        if (auto w = r.integer("half_width", false, 3, 64))
            scene.halfWidthVoxels = static_cast<int>(*w);
        r.finish();
    }
    if (const Json* m = root.object("mesh", false)) {
        JsonObjectReader r(*m, "/mesh", sink);
        if (auto a = r.number("adaptivity", false)) {
            if (*a >= 0.0 && *a <= 1.0)
                scene.adaptivity = *a;
            else
                sink.error("/mesh/adaptivity",
                           "expected a number in [0, 1], got " + describeNumber(*a));
        }
        r.finish();
    }
    if (const Json* s = root.object("subdivide", false)) {
        JsonObjectReader r(*s, "/subdivide", sink);
        if (auto l = r.integer("levels", false, 0, 6)) scene.subdivideLevels = static_cast<int>(*l);
        r.finish();
    }
    if (auto q = root.string("default_quality", false)) {
        if (*q == "preview" || *q == "final")
            scene.defaultQuality = *q;
        else
            sink.error("/default_quality", "expected \"preview\" or \"final\", got \"" + *q + "\"");
    }
    if (const Json* pv = root.object("preview", false)) {
        JsonObjectReader r(*pv, "/preview", sink);
        if (auto v = r.number("voxel_size", false, 0.0)) scene.preview.voxelSize = *v;
        if (auto f = r.number("fps", false, 0.0, kMaxFps)) scene.preview.fps = *f;
        if (auto l = r.integer("subdivide_levels", false, 0, 6))
            scene.preview.subdivideLevels = int(*l);
        r.finish();
        // The preview's frame rate renumbers the same seconds (applyQuality): as many frames at
        // most.
        const double seconds = (scene.frameEnd - scene.frameStart) / scene.fps;
        if (scene.preview.fps && std::floor(seconds * *scene.preview.fps + 1e-9) + 1 > kMaxFrames)
            sink.error("/preview/fps",
                       "expected at most " + std::to_string(kMaxFrames) + " preview frames, got " +
                           describeNumber(std::floor(seconds * *scene.preview.fps + 1e-9) + 1) +
                           " (" + describeNumber(seconds) + " s at " +
                           describeNumber(*scene.preview.fps) + " fps)");
    }
}

/// "outputs".
void readOutputs(JsonObjectReader& root, DiagnosticSink& sink, Scene& scene) {
    if (const Json* o = root.object("outputs", false)) {
        JsonObjectReader r(*o, "/outputs", sink);
        if (auto b = r.boolean("gltf", false)) scene.outputs.gltf = *b;
        if (auto b = r.boolean("draco", false)) scene.outputs.draco = *b;
        if (auto b = r.boolean("usd", false)) scene.outputs.usd = *b;
        if (auto b = r.boolean("uv", false)) scene.outputs.uv = *b;
        if (auto b = r.boolean("density", false)) scene.outputs.density = *b;
        if (auto b = r.boolean("velocity", false)) scene.outputs.velocity = *b;
        if (auto b = r.boolean("rest", false)) scene.outputs.rest = *b;
        if (auto b = r.boolean("gltf_per_frame", false)) scene.outputs.gltfPerFrame = *b;
        if (auto f = r.oneOf("mesh_format", false, "ply", "obj")) scene.outputs.meshFormat = *f;
        if (auto l = r.oneOf("usd_layout", false, "clips", "flattened"))
            scene.outputs.usdLayout = *l;
        r.finish();
    }
}

/// The times tracks are checked at: where the scene samples them, every frame and three points
/// between.
std::vector<double> trackCheckTimes(const Scene& scene) {
    std::vector<double> checkTimes;
    for (int f = scene.frameStart; f <= scene.frameEnd && f - scene.frameStart < kMaxFrames; ++f)
        for (int sub = 0; sub < 4 && (sub == 0 || f < scene.frameEnd); ++sub)
            checkTimes.push_back(scene.timeOfFrame(f) + sub / (4.0 * scene.fps));
    return checkTimes;
}

/// The scene's content: its "tree", its creatures ("anemone", "starfish", "response", "floor"),
/// or both.
void readContent(const Json& doc, JsonObjectReader& root, const std::string& fileName,
                 const NodeRegistry& registry, TrackReader& tracks, DiagnosticSink& sink,
                 Scene& scene) {
    const bool hasCreatures = root.has("anemone") || root.has("starfish");
    if (const Json* tree = root.get("tree"))
        readNode(*tree, "/tree", registry, tracks, sink, scene.root);
    else if (!hasCreatures)
        sink.error("/tree", "required field is missing (or give an \"anemone\" or a \"starfish\")");
    if (hasCreatures) {
        for (const char* key : {"anemone", "starfish", "response", "floor"}) root.get(key);
        scene.creatures =
            readCreatures(doc, fileName, tracks, sink, scene.timeOfFrame(scene.frameStart),
                          scene.timeOfFrame(scene.frameEnd), scene.fps);
    }
}

/// The load's work (scene.loadWork) and whether any node has a material; the nodes posed a
/// frame and the frames posed go to `nodeCount` and `frames`, for the pose limit's message.
void countLoadWork(const TrackReader& tracks, Scene& scene, double& nodeCount, double& frames) {
    std::function<bool(const NodeTemplate&)> anyMaterial = [&](const NodeTemplate& n) {
        if (n.materialColor) return true;
        for (const NodeTemplate& c : n.children)
            if (anyMaterial(c)) return true;
        return false;
    };
    scene.hasMaterials = scene.creatures || (scene.root.type && anyMaterial(scene.root));
    scene.tracks = tracks.byPointer();
    scene.loadWork.sampleTimes = tracks.sampleTimes();
    scene.loadWork.trackWork = tracks.loadWork();
    if (scene.creatures) {
        scene.loadWork.contactSteps = scene.creatures->contactSteps;
        scene.loadWork.contactWork = scene.creatures->contactWork;
    }
    // The stages pose every frame before they write the first (bounds, range): capped.
    std::function<double(const NodeTemplate&)> nodes = [&](const NodeTemplate& n) {
        double c = 1.0;
        for (const NodeTemplate& k : n.children) c += nodes(k);
        return c;
    };
    nodeCount = scene.root.type ? nodes(scene.root) : 0.0;
    if (scene.creatures && scene.creatures->anemone)
        for (int n : scene.creatures->anemone->species().tentacles.pattern) nodeCount += n;
    if (scene.creatures && scene.creatures->starfish) {
        const StarfishSpecies& s = scene.creatures->starfish->species();
        nodeCount += s.arms * (1.0 + s.bumpsPerArm);
    }
    frames = scene.frameEnd - scene.frameStart + 1.0;
    if (scene.preview.fps)  // the preview's frames at its rate (applyQuality)
        frames =
            std::max(frames, std::floor((frames - 1) / scene.fps * *scene.preview.fps + 1e-9) + 1);
    scene.loadWork.poseWork = nodeCount * frames;
}

/// "subject": a part by name or pointer, or a node of the tree by pointer.
void readSubject(JsonObjectReader& root, DiagnosticSink& sink, Scene& scene) {
    if (auto subject = root.string("subject", false)) {
        // A part by name or pointer, or a node of the tree by pointer (pipeline/tools/preview.h).
        std::vector<std::string> parts;
        if (scene.creatures && scene.creatures->anemone) parts.push_back("anemone");
        if (scene.creatures && scene.creatures->starfish) parts.push_back("starfish");
        if (scene.root.type) parts.push_back("tree");
        const bool pointer = !subject->empty() && (*subject)[0] == '/';
        const std::string part = pointer ? subject->substr(1) : *subject;
        std::function<bool(const NodeTemplate&)> hasNode = [&](const NodeTemplate& n) {
            if (n.path == *subject) return true;
            for (const NodeTemplate& c : n.children)
                if (hasNode(c)) return true;
            return false;
        };
        if (std::find(parts.begin(), parts.end(), part) != parts.end() ||
            (scene.root.type && hasNode(scene.root)))
            scene.subject = *subject;
        else
            sink.error("/subject",
                       "expected a part of the scene (anemone, starfish, tree, as they "
                       "are in it) or the JSON pointer of a node under /tree, got \"" +
                           *subject + "\"");
    }
}

/// Out of OpenVDB's range at the first or last frame, at the finer of the two qualities' voxel
/// sizes (the stages check every frame before they write). @throw ConfigError.
void checkIndexRange(const Scene& scene) {
    const double finest =
        std::min(scene.voxelSize, scene.preview.voxelSize.value_or(scene.voxelSize));
    for (int frame : {scene.frameStart, scene.frameEnd}) {
        try {
            if (auto d = scene.indexRangeProblem(scene.timeOfFrame(frame), finest))
                throw ConfigError({*d});
        } catch (const ValueError& e) {
            break;  // a parameter out of range there: the stages report it with its frame
        }
    }
}

/// Scene::structureHash of the scene read from `doc`.
std::string structureHash(const Json& doc, const Scene& scene) {
    if (!doc.is_object()) return contentHash(doc.dump());
    Json structure = doc;
    structure.erase("subject");
    if (!scene.creatures) structure.erase("tracks");
    // The creatures' shapes and materials are in their sectionsHash (presets' contents
    // included); their animation and the response's, in each frame's poses
    // (CreatureScene::poseKey).
    if (scene.creatures)
        for (const char* section : {"anemone", "starfish", "floor", "response"})
            structure.erase(section);
    for (const auto& entry : scene.tracks) {
        const std::string& pointer = entry.first;
        if (pointer.rfind("/tree/", 0) != 0) continue;
        try {
            const Json::json_pointer at(pointer);
            // A track inside another track's definition is gone with it (the map is sorted).
            if (structure.contains(at)) structure[at] = nullptr;
        } catch (const Json::exception&) {
            // A pointer of a parameter left at its default: not in the file.
        }
    }
    return contentHash(structure.dump() + "\n" +
                       (scene.creatures ? scene.creatures->sectionsHash : std::string()));
}

}  // namespace

Scene parseScene(const std::string& text, const std::string& fileName,
                 const NodeRegistry& registry) {
    const Json doc = parseJsonWithComments(text, fileName);
    DiagnosticSink sink(fileName);
    JsonObjectReader root(doc, "", sink);
    Scene scene;
    scene.sourcePath = fileName;
    scene.sourceHash = contentHash(text);
    readNameAndFrames(root, sink, scene);
    readStageSettings(root, sink, scene);
    readOutputs(root, sink, scene);
    TrackReader tracks(root.get("tracks"), sink, trackCheckTimes(scene));
    readContent(doc, root, fileName, registry, tracks, sink, scene);
    tracks.readUnreferenced();
    double nodeCount = 0.0, frames = 0.0;
    countLoadWork(tracks, scene, nodeCount, frames);
    readSubject(root, sink, scene);
    scene.structureHash = structureHash(doc, scene);
    if (scene.loadWork.poseWork > kMaxPoseWork)
        sink.error("/frames/end",
                   "posing the scene's " + describeNumber(nodeCount) + " nodes at each of its " +
                       describeNumber(frames) + " frames (" +
                       describeNumber(scene.loadWork.poseWork) + ") is more than the limit of " +
                       describeNumber(kMaxPoseWork) + ": expected fewer frames or fewer nodes");
    root.finish();
    sink.throwIfAny();
    checkIndexRange(scene);
    return scene;
}

namespace {

/// The farthest coordinate of a box from the origin, metres; NaN stays NaN.
double reach(const Box3& b) {
    double r = 0.0;
    for (int k = 0; k < 3; ++k)
        for (double v : {b.lo[k], b.hi[k]})
            r = std::isnan(v) ? v : std::isnan(r) ? r : std::max(r, std::abs(v));
    return r;
}

/// A bounded surface beyond `limit` metres (infinite boxes are the nodes without bounds).
bool beyond(const Box3& b, double limit) {
    if (b.empty()) return false;
    const double r = reach(b);
    return std::isnan(r) || (std::isfinite(r) && r > limit);
}

}  // namespace

bool withinIndexRange(const Box3& b, double voxelSize) {
    return !beyond(b, kMaxVoxelIndex * voxelSize);
}

namespace {

/// The deepest node of the template whose posed surface lies beyond limit, by pointer.
std::optional<std::string> deepestBeyond(const NodeTemplate& n, double t, double limit) {
    if (!beyond(n.pose(t)->bounds(), limit)) return std::nullopt;
    for (const NodeTemplate& c : n.children)
        if (auto p = deepestBeyond(c, t, limit)) return p;
    return n.path;
}

}  // namespace

std::optional<Diagnostic> Scene::indexRangeProblem(double t, double voxel) const {
    const double limit = kMaxVoxelIndex * voxel;
    const NodePtr whole = pose(t);
    const Box3 b = whole->bounds();
    if (!beyond(b, limit)) return std::nullopt;
    Diagnostic d;
    d.file = sourcePath;
    if (root.type)
        if (auto p = deepestBeyond(root, t, limit)) d.pointer = *p;
    if (d.pointer.empty() && creatures) {
        const bool starAway = creatures->starfishPath &&
                              reach(Box3::around(creatures->starfishPath->at(t), 0.0)) > limit;
        d.pointer = starAway ? "/starfish/path" : "/anemone/position";
    }
    d.message = "the surface reaches " + describeNumber(reach(b)) +
                " m from the origin at t = " + describeNumber(t) + " s: at the voxel size " +
                describeNumber(voxel) + " m that is beyond the " + describeNumber(kMaxVoxelIndex) +
                " voxels OpenVDB's coordinates hold; expected a scene within " +
                describeNumber(limit) + " m of the origin (or a larger voxel size)";
    return d;
}

NodePtr Scene::pose(double timeSeconds) const {
    if (!creatures) return root.pose(timeSeconds);
    NodePtr c = creatures->pose(timeSeconds);
    if (!root.type) return c;
    return std::make_shared<Union>(std::vector<NodePtr>{c, root.pose(timeSeconds)});
}

NodePtr Scene::restPose(double timeSeconds) const {
    const double start = timeOfFrame(frameStart);
    if (!creatures) return root.pose(start);
    NodePtr c = creatures->restPose(timeSeconds);
    if (!root.type) return c;
    return std::make_shared<Union>(std::vector<NodePtr>{c, root.pose(start)});
}

Scene loadScene(const std::string& path, const NodeRegistry& registry) {
    InputFile file = readInputFile(path);
    if (!file.text) {
        // A scene that cannot be read is bad input (exit 2), not an internal failure.
        Diagnostic d;
        d.file = path;
        d.message = "the scene file " + file.problem;
        throw ConfigError({d});
    }
    return parseScene(*file.text, path, registry);
}

}  // namespace blobflow
