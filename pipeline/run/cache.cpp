#include "pipeline/run/cache.h"

#include "core/atomic_file.h"
#include "core/io_error.h"
#include "core/json_reader.h"
#include "exporters/formats/obj.h"
#include "exporters/formats/ply.h"
#include "nodes/creatures/creature_scene.h"
#include "pipeline/run/frames.h"
#include "pipeline/run/scene_parts.h"
#include "pipeline/stages/creature_labels.h"
#include "pipeline/stages/levelset.h"

#include <cmath>
#include <filesystem>
#include <glm/vector_relational.hpp>

namespace blobflow {
namespace {

bool hasExtension(const std::string& path, const std::string& extension) {
    return path.size() >= extension.size() &&
           path.compare(path.size() - extension.size(), extension.size(), extension) == 0;
}

}  // namespace

CacheManifest CacheManifest::fromScene(const Scene& scene) {
    CacheManifest m;
    m.name = scene.name;
    m.fps = scene.fps;
    m.frameStart = scene.frameStart;
    m.frameEnd = scene.frameEnd;
    m.voxelSize = scene.voxelSize;
    m.adaptivity = scene.adaptivity;
    m.subdivideLevels = scene.subdivideLevels;
    m.outputs = scene.outputs;
    m.sceneFile = scene.sourcePath;
    m.sceneHash = scene.sourceHash;
    m.colors = scene.hasMaterials;
    m.parts = scenePartNames(scene);
    m.translucency = scenePartTranslucency(scene);
    m.subject = scene.subject;
    m.quality = scene.quality;
    if (scene.creatures) {
        const SeaFloor& f = scene.creatures->floor;
        // Its size's square below the anemone, or the ground the creatures cover over the shot.
        const Box3 extent = scene.creatures->floorExtent(scene.timeOfFrame(scene.frameStart),
                                                         scene.timeOfFrame(scene.frameEnd));
        FloorLook floor;
        floor.height = f.height;
        floor.x0 = extent.lo.x, floor.x1 = extent.hi.x;
        floor.z0 = extent.lo.z, floor.z1 = extent.hi.z;
        floor.color = glm::vec3(f.material.baseColor);
        floor.roughness = f.material.roughness;
        m.floor = floor;
    }
    const float shell = blobflow::attributeShellVoxels(scene.adaptivity, scene.subdivideLevels);
    if (shell != kWholeBand) m.attributeShellVoxels = shell;
    return m;
}

std::string CacheDir::vdbFile(int frame) const { return mName + "." + paddedFrame(frame) + ".vdb"; }
std::string CacheDir::clipFile(int frame) const {
    return mName + "_clip." + paddedFrame(frame) + ".usda";
}
std::string CacheDir::meshPath(int frame) const {
    return mDir + "/" + mName + "_mesh." + paddedFrame(frame) + "." + mMeshFormat;
}
std::string CacheDir::frameGlbPath(int frame) const {
    return mDir + "/" + mName + "." + paddedFrame(frame) + ".glb";
}
std::string CacheDir::gltfPartPath(int frame) const {
    return mDir + "/" + mName + "_glb." + paddedFrame(frame) + ".part";
}
std::string CacheDir::subdPath(int frame) const {
    return mDir + "/" + mName + "_subd." + paddedFrame(frame) + "." + mMeshFormat;
}
std::string CacheDir::statePath(int frame) const {
    return mDir + "/" + mName + "_state." + paddedFrame(frame) + ".json";
}

std::string writeMeshCache(const std::string& path, const Mesh& mesh,
                           openvdb::util::NullInterrupter* interrupter, FileSync sync) {
    return hasExtension(path, ".obj") ? writeObj(path, mesh, interrupter, sync)
                                      : writePly(path, mesh, interrupter, sync);
}

Mesh readMeshCache(const std::string& path) { return parseMeshCache(readFile(path), path); }

Mesh parseMeshCache(const std::string& bytes, const std::string& path) {
    Mesh mesh = hasExtension(path, ".obj") ? parseObj(bytes, path) : parsePly(bytes, path);
    // What the later stages need of a mesh: refused here, with the file, not deep in an exporter.
    try {
        validateMesh(mesh);
    } catch (const std::invalid_argument& e) {
        throw CacheFileError(path + ": " + e.what());
    }
    for (const auto* values : {&mesh.positions, &mesh.normals, &mesh.colors})
        for (const glm::vec3& v : *values)
            if (!(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z)))
                throw CacheFileError(path + ": expected finite coordinates, found NaN or Inf");
    return mesh;
}

void makeDirectories(const std::string& dir) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw IoError(dir + ": cannot create folder: " + ec.message());
}

bool fileExists(const std::string& path) {
    std::error_code ec;
    return std::filesystem::is_regular_file(path, ec);
}

void writeManifest(const std::string& dir, const CacheManifest& m) {
    makeDirectories(dir);
    Json j = {{"schema", "blobflow.cache"},
              {"version", 1},
              {"name", m.name},
              {"fps", m.fps},
              {"frames", {{"start", m.frameStart}, {"end", m.frameEnd}}},
              {"voxel_size", m.voxelSize},
              {"adaptivity", m.adaptivity},
              {"subdivide_levels", m.subdivideLevels},
              {"outputs",
               {{"gltf", m.outputs.gltf},
                {"draco", m.outputs.draco},
                {"usd", m.outputs.usd},
                {"uv", m.outputs.uv},
                {"density", m.outputs.density},
                {"velocity", m.outputs.velocity},
                {"rest", m.outputs.rest},
                {"gltf_per_frame", m.outputs.gltfPerFrame},
                {"mesh_format", m.outputs.meshFormat},
                {"usd_layout", m.outputs.usdLayout}}},
              {"scene_file", m.sceneFile},
              {"scene_hash", m.sceneHash},
              {"colors", m.colors},
              {"parts", m.parts}};
    if (!m.subject.empty()) j["subject"] = m.subject;  // absent: caches stay as they were
    for (const auto& [part, t] : m.translucency)       // absent where every part is opaque
        j["translucency"][part] = {
            {"transmission", t.transmission},
            {"thickness", t.thickness},
            {"attenuation_color",
             {t.attenuationColor.x, t.attenuationColor.y, t.attenuationColor.z}},
            {"attenuation_distance", t.attenuationDistance},
            {"ior", t.ior}};
    if (!m.quality.empty()) j["quality"] = m.quality;
    if (m.floor)
        j["floor"] = {{"height", m.floor->height},
                      {"extent", {m.floor->x0, m.floor->z0, m.floor->x1, m.floor->z1}},
                      {"color", {m.floor->color.x, m.floor->color.y, m.floor->color.z}},
                      {"roughness", m.floor->roughness}};
    if (m.attributeShellVoxels) j["attribute_shell_voxels"] = *m.attributeShellVoxels;
    if (m.bounds)
        j["bounds"] = {{"lo", {m.bounds->lo.x, m.bounds->lo.y, m.bounds->lo.z}},
                       {"hi", {m.bounds->hi.x, m.bounds->hi.y, m.bounds->hi.z}}};
    writeFileAtomically(CacheDir(dir, m.name).manifestPath(), j.dump(2) + "\n");
}

CacheManifest readManifest(const std::string& dir) {
    const std::string path = dir + "/blobflow.json";
    if (!fileExists(path)) {
        Diagnostic d;
        d.file = dir;
        d.message =
            "not a blobflow cache folder (no blobflow.json): run `blobflow levelset "
            "SCENE.json --out " +
            dir + "` first";
        throw ConfigError({d});
    }
    return parseManifest(readFile(path), path);
}

namespace {

/// The manifest's "frames": {"start", "end"}, a range of at most kMaxFrames.
void readManifestFrames(const Json& f, CacheManifest& m, DiagnosticSink& sink) {
    JsonObjectReader fr(f, "/frames", sink);
    const auto start = fr.integer("start", true, 0, 9999999);
    const auto end = fr.integer("end", true, 0, 9999999);
    if (start) m.frameStart = static_cast<int>(*start);
    if (end) m.frameEnd = static_cast<int>(*end);
    if (start && end && !(*end >= *start && *end - *start < kMaxFrames))
        sink.error("/frames/end", "expected an end frame >= the start frame and at most " +
                                      std::to_string(kMaxFrames) + " frames");
    fr.finish();
}

/// The manifest's "outputs", the later ones optional (caches of older versions lack them).
void readManifestOutputs(const Json& o, CacheManifest& m, DiagnosticSink& sink) {
    JsonObjectReader orr(o, "/outputs", sink);
    if (auto b = orr.boolean("gltf", true)) m.outputs.gltf = *b;
    if (auto b = orr.boolean("draco", true)) m.outputs.draco = *b;
    if (auto b = orr.boolean("usd", true)) m.outputs.usd = *b;
    // Optional: caches written before texture coordinates existed have none.
    if (auto b = orr.boolean("uv", false)) m.outputs.uv = *b;
    // Optional likewise: caches from before these outputs existed.
    if (auto b = orr.boolean("density", false)) m.outputs.density = *b;
    // Caches from before velocities and rest positions have neither.
    m.outputs.velocity = orr.boolean("velocity", false).value_or(false);
    m.outputs.rest = orr.boolean("rest", false).value_or(false);
    if (auto b = orr.boolean("gltf_per_frame", false)) m.outputs.gltfPerFrame = *b;
    // Caches of versions before PLY have OBJ meshes.
    m.outputs.meshFormat = "obj";
    if (auto f = orr.oneOf("mesh_format", false, "ply", "obj")) m.outputs.meshFormat = *f;
    // Caches of versions before value clips have a flattened stage.
    m.outputs.usdLayout = "flattened";
    if (auto l = orr.oneOf("usd_layout", false, "clips", "flattened")) m.outputs.usdLayout = *l;
    orr.finish();
}

/// The manifest's "bounds": {"lo": [x, y, z], "hi": [x, y, z]}, lo <= hi.
void readManifestBounds(const Json& b, CacheManifest& m, DiagnosticSink& sink) {
    const auto corner = [&](const char* key) -> std::optional<glm::vec3> {
        const auto it = b.find(key);
        if (it == b.end() || !it->is_array() || it->size() != 3) return std::nullopt;
        glm::vec3 v;
        for (int k = 0; k < 3; ++k) {
            if (!(*it)[k].is_number()) return std::nullopt;
            v[k] = (*it)[k].get<float>();
        }
        return v;
    };
    const auto lo = b.is_object() ? corner("lo") : std::nullopt;
    const auto hi = b.is_object() ? corner("hi") : std::nullopt;
    if (lo && hi && glm::all(glm::lessThanEqual(*lo, *hi)))
        m.bounds = MeshBounds{*lo, *hi};
    else
        sink.error("/bounds", "expected {\"lo\": [x, y, z], \"hi\": [x, y, z]} with lo <= hi");
}

/// The manifest's "floor": {"height", "extent": [x0, z0, x1, z1], "color", "roughness"}.
void readManifestFloor(const Json& f, CacheManifest& m, DiagnosticSink& sink) {
    const auto numbers = [&](const char* key, size_t n) {
        std::vector<double> out;
        const auto it = f.find(key);
        if (it == f.end() || !it->is_array() || it->size() != n) return out;
        for (const Json& x : *it)
            if (x.is_number()) out.push_back(x.get<double>());
        return out.size() == n ? out : std::vector<double>{};
    };
    const auto number = [&](const char* key) -> std::optional<double> {
        const auto it = f.find(key);
        if (it == f.end() || !it->is_number()) return std::nullopt;
        return it->get<double>();
    };
    const auto height = f.is_object() ? number("height") : std::nullopt;
    const auto roughness = f.is_object() ? number("roughness") : std::nullopt;
    const std::vector<double> e = f.is_object() ? numbers("extent", 4) : std::vector<double>{};
    const std::vector<double> c = f.is_object() ? numbers("color", 3) : std::vector<double>{};
    if (!height || !roughness || e.empty() || c.empty() || !(e[0] < e[2] && e[1] < e[3])) {
        sink.error("/floor",
                   "expected {\"height\", \"extent\": [x0, z0, x1, z1] with x0 < x1 and z0 < z1, "
                   "\"color\": [r, g, b], \"roughness\"}");
        return;
    }
    m.floor = FloorLook{"floor",   *height, e[0], e[1], e[2], e[3], glm::vec3(c[0], c[1], c[2]),
                        *roughness};
}

/// The manifest's "translucency": per translucent part, its Translucency.
void readManifestTranslucency(const Json& t, CacheManifest& m, DiagnosticSink& sink) {
    if (!t.is_object()) {
        sink.error("/translucency", "expected an object of parts");
        return;
    }
    for (const auto& [part, value] : t.items()) {
        JsonObjectReader r(value, "/translucency/" + part, sink);
        if (!value.is_object()) {
            sink.error(r.pointer(), "expected an object");
            continue;
        }
        Translucency x;
        if (auto v = r.number("transmission", true, std::nullopt, 1.0)) x.transmission = *v;
        if (auto v = r.number("thickness", true, std::nullopt)) x.thickness = *v;
        if (auto v = r.number("attenuation_distance", true, std::nullopt))
            x.attenuationDistance = *v;
        if (auto v = r.number("ior", true, std::nullopt, 3.0)) x.ior = *v;
        const Json* c = r.get("attenuation_color");
        if (c && c->is_array() && c->size() == 3 && (*c)[0].is_number() && (*c)[1].is_number() &&
            (*c)[2].is_number())
            x.attenuationColor =
                glm::vec3((*c)[0].get<float>(), (*c)[1].get<float>(), (*c)[2].get<float>());
        else
            sink.error(r.pointerOf("attenuation_color"), "expected [r, g, b]");
        if (!(x.transmission >= 0.0 && x.thickness >= 0.0 && x.attenuationDistance >= 0.0 &&
              x.ior >= 1.0))
            sink.error(r.pointer(),
                       "expected transmission, thickness and attenuation_distance "
                       ">= 0 and an ior >= 1");
        r.finish();
        m.translucency[part] = x;
    }
}

}  // namespace

CacheManifest parseManifest(const std::string& text, const std::string& path) {
    const Json j = parseJsonWithComments(text, path);
    DiagnosticSink sink(path);
    JsonObjectReader r(j, "", sink);
    CacheManifest m;
    if (auto s = r.string("schema", true); s && *s != "blobflow.cache")
        sink.error("/schema", "expected \"blobflow.cache\", got \"" + *s + "\"");
    r.integer("version", true, 1);
    if (auto v = r.string("name", true)) {  // it names files: the scene's rule
        if (auto problem = outputNameProblem(*v))
            sink.error("/name", *problem);
        else
            m.name = *v;
    }
    // The scene's ranges (a manifest edited by hand is bad input, not an internal error later).
    if (auto v = r.number("fps", true, 0.0, kMaxFps)) m.fps = *v;
    if (const Json* f = r.object("frames", true)) readManifestFrames(*f, m, sink);
    if (auto v = r.number("voxel_size", true, 0.0)) m.voxelSize = *v;
    if (auto v = r.number("adaptivity", true, -1.0, 1.0)) {
        if (*v >= 0.0)
            m.adaptivity = *v;
        else
            sink.error("/adaptivity", "expected a number in [0, 1]");
    }
    if (auto v = r.integer("subdivide_levels", true, 0, 6))
        m.subdivideLevels = static_cast<int>(*v);
    if (const Json* o = r.object("outputs", true)) readManifestOutputs(*o, m, sink);
    if (auto v = r.string("scene_file", true)) m.sceneFile = *v;
    if (auto v = r.string("scene_hash", true)) m.sceneHash = *v;
    if (auto v = r.boolean("colors", false)) m.colors = *v;  // optional: older caches
    if (const Json* p = r.get("parts")) {  // optional: older caches (their meshes name them)
        bool ok = p->is_array();
        for (size_t i = 0; ok && i < p->size(); ++i) {
            ok = (*p)[i].is_string() && !(*p)[i].get<std::string>().empty();
            if (ok) m.parts.push_back((*p)[i].get<std::string>());
        }
        if (!ok) sink.error("/parts", "expected an array of part names");
    }
    if (auto v = r.string("subject", false)) {  // optional: only scenes that name one
        if (v->empty())
            sink.error("/subject", "expected a part name or a JSON pointer of a node");
        else
            m.subject = *v;
    }
    if (auto v = r.string("quality", false)) {  // optional: caches of older versions have none
        if (*v == "preview" || *v == "final")
            m.quality = *v;
        else
            sink.error("/quality", "expected \"preview\" or \"final\", got \"" + *v + "\"");
    }
    if (const Json* b = r.get("bounds")) readManifestBounds(*b, m, sink);  // optional: older caches
    if (const Json* t = r.get("translucency")) readManifestTranslucency(*t, m, sink);  // optional
    if (const Json* f = r.get("floor")) readManifestFloor(*f, m, sink);  // only with creatures
    // Optional: written only where the attribute grids hold less than the whole band.
    if (auto v = r.number("attribute_shell_voxels", false, 0.0)) m.attributeShellVoxels = *v;
    r.finish();
    sink.throwIfAny();
    return m;
}

}  // namespace blobflow
