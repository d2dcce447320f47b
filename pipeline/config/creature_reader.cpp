#include "pipeline/config/creature_reader.h"

#include "core/atomic_file.h"
#include "core/config_error.h"
#include "core/io_error.h"
#include "core/value_error.h"
#include "nodes/tracks/noise_track.h"
#include "pipeline/config/load_limits.h"
#include "pipeline/config/scene.h"
#include "pipeline/config/track_reader.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <filesystem>
#include <iterator>

namespace blobflow {

namespace {

/// "PATH is not UTF-8 JSON: 3:14: ..." for a preset that does not parse.
std::string presetProblem(const Diagnostic& d) {
    const std::string where = std::to_string(d.line) + ":" + std::to_string(d.column) + ": ";
    const std::string malformed = "malformed JSON: ";
    if (d.message.rfind(malformed, 0) == 0)
        return d.file + " is not UTF-8 JSON: " + where + d.message.substr(malformed.size());
    return d.file + ":" + where + d.message;
}

/// A section of the scene, laid over the species preset it names ("preset": PATH, relative to
/// the scene file): the scene's own keys win, objects merge key by key (JSON merge patch).
Json withPreset(const Json& section, const std::string& pointer, const std::string& sceneFile,
                DiagnosticSink& sink) {
    if (!section.is_object() || !section.contains("preset")) return section;
    const Json& name = section["preset"];
    Json own = section;
    own.erase("preset");
    if (!name.is_string()) {
        sink.error(pointer + "/preset",
                   "expected the path of a preset file, got " + describeJsonType(name));
        return own;
    }
    const std::filesystem::path path =
        std::filesystem::path(sceneFile).parent_path() / name.get<std::string>();
    const InputFile file = readInputFile(path.string());
    if (!file.text) {
        sink.error(pointer + "/preset", "the preset " + path.string() + " " + file.problem);
        return own;
    }
    Json merged;
    try {
        merged = parseJsonWithComments(*file.text, path.string());
    } catch (const ConfigError& e) {  // named from the scene: its file and the pointer of "preset"
        sink.error(pointer + "/preset", "the preset " + presetProblem(e.diagnostics().front()));
        return own;
    }
    if (!merged.is_object()) {
        sink.error(pointer + "/preset", "the preset " + path.string() + " is not a JSON object");
        return own;
    }
    merged.merge_patch(own);
    return merged;
}

// ---- the creature sections' fields, each declared once ----------------------------------------
//
// Each field of a section is a Field (core/field.h); the readers below read a field only through
// its declaration, and only from its own section's table (FieldReader checks it), so a name is
// written once and `blobflow nodes` lists exactly what is read.

using T = FieldType;
using N = FieldNeed;

/// The shapes of the creature sections' fields.
namespace decl {

/// A length > 0 (m).
Field length(const char* name, const char* doc) {
    return {name, T::Number, N::Optional, doc, "", 0.0, {}, {}, {}, "m"};
}
/// A number in (above, max].
Field number(const char* name, const char* doc, std::optional<double> above,
             std::optional<double> max, N need = N::Optional) {
    return {name, T::Number, need, doc, "", above, {}, max};
}
/// A whole number in [min, max].
Field integer(const char* name, const char* doc, double min, double max, N need = N::Optional) {
    return {name, T::Integer, need, doc, "", {}, min, max};
}
/// Numbers or Integers, each in [min, max].
Field list(T type, const char* name, const char* doc, double min, double max,
           const char* unit = "") {
    return {name, type, N::Optional, doc, "", {}, min, max, {}, unit};
}
/// An object, or an array of objects (Objects), of the section `takes` names.
Field object(const char* name, const char* doc, const char* takes, T type = T::Object) {
    return {name, type, N::Optional, doc, "", {}, {}, {}, {}, "", takes};
}
/// A name out of `choices`, required.
Field choice(const char* name, const char* doc, std::vector<std::string> choices) {
    return {name, T::Choice, N::Required, doc, "", {}, {}, {}, std::move(choices)};
}
/// A string, a point or a track.
Field other(T type, const char* name, const char* doc, const char* unit = "",
            N need = N::Optional) {
    return {name, type, need, doc, "", {}, {}, {}, {}, unit};
}

}  // namespace decl

/// A length field into `out`, if given.
void readLength(FieldReader& r, const Field& f, double& out) {
    if (auto x = r.number(f)) out = *x;
}

/// A Point field: [x, y, z].
std::optional<Vec3> readPoint(FieldReader& r, const Field& f) {
    const Json* v = r.get(f);
    if (!v) return std::nullopt;
    if (!v->is_array() || v->size() != 3 || !(*v)[0].is_number() || !(*v)[1].is_number() ||
        !(*v)[2].is_number()) {
        r.sink().error(r.pointerOf(f), "expected [x, y, z], got " + describeJsonType(*v));
        return std::nullopt;
    }
    return Vec3((*v)[0].get<double>(), (*v)[1].get<double>(), (*v)[2].get<double>());
}

constexpr double kMaxSeed = double(1LL << 53);

// /.../material (the anemone's materials/*, the star's material)
const Field kMatColor = decl::list(T::Numbers, "color", "linear RGB [r, g, b]", 0.0, 1.0);
const Field kMatRoughness = decl::number("roughness", "in [0, 1]", {}, 1.0);
const CreatureSection kMaterialSection{
    "material", "a material: {\"color\", \"roughness\"}", {&kMatColor, &kMatRoughness}};

void readMaterial(FieldReader& parent, const Field& key, Material& m) {
    const Json* v = parent.object(key);
    if (!v) return;
    FieldReader r(*v, parent.pointerOf(key), parent.sink(), kMaterialSection.fields);
    if (auto c = r.numbers(kMatColor)) {
        if (c->size() == 3)
            m.baseColor = Vec3((*c)[0], (*c)[1], (*c)[2]);
        else
            r.sink().error(r.pointerOf(kMatColor), "expected [r, g, b] in [0, 1]");
    }
    if (auto x = r.number(kMatRoughness)) {
        if (*x >= 0.0)
            m.roughness = *x;
        else
            r.sink().error(r.pointerOf(kMatRoughness), "expected a number in [0, 1]");
    }
    r.finish();
}

// /.../translucency (the anemone's, the star's): the tissue's, for renderers
const Field kTrTransmission = decl::number(
    "transmission", "share of light that passes through, in [0, 1] (0 opaque)", {}, 1.0);
const Field kTrThickness = {
    "thickness", T::Number, N::Optional, "how thick the tissue is where light crosses it",
    "",          {},        0.0,         {},
    {},          "m"};
const Field kTrColor = decl::list(T::Numbers, "attenuation_color",
                                  "linear RGB [r, g, b] white light takes after "
                                  "attenuation_distance inside",
                                  0.0, 1.0);
const Field kTrDistance = decl::length("attenuation_distance", "see attenuation_color");
const Field kTrIor = {"ior", T::Number, N::Optional, "index of refraction, in [1, 3]",
                      "",    {},        1.0,         3.0};
const CreatureSection kTranslucencySection{
    "translucency",
    "how light passes through the tissue (glTF KHR_materials_transmission/volume/ior, USD "
    "opacity/ior)",
    {&kTrTransmission, &kTrThickness, &kTrColor, &kTrDistance, &kTrIor}};

void readTranslucency(FieldReader& parent, const Field& key, Translucency& t) {
    const Json* v = parent.object(key);
    if (!v) return;
    FieldReader r(*v, parent.pointerOf(key), parent.sink(), kTranslucencySection.fields);
    if (auto x = r.number(kTrTransmission)) {
        if (*x >= 0.0)
            t.transmission = *x;
        else
            r.sink().error(r.pointerOf(kTrTransmission), "expected a number in [0, 1]");
    }
    if (auto x = r.number(kTrThickness)) t.thickness = *x;
    if (auto c = r.numbers(kTrColor)) {
        if (c->size() == 3)
            t.attenuationColor = glm::vec3(float((*c)[0]), float((*c)[1]), float((*c)[2]));
        else
            r.sink().error(r.pointerOf(kTrColor), "expected [r, g, b] in [0, 1]");
    }
    readLength(r, kTrDistance, t.attenuationDistance);
    if (auto x = r.number(kTrIor)) t.ior = *x;
    r.finish();
}

// /anemone
const Field kAnSpecies = decl::other(T::Text, "species", "the species' name, for people");
const Field kAnPosition = decl::other(T::Point, "position", "the anemone's position", "m");
const Field kAnPath =
    decl::other(T::Vec3, "path",
                "placement: translate(path(t)) * matrix(t), after the response's own motion", "m");
const Field kAnMatrix = decl::other(T::Matrix, "matrix", "placement: see path");
const Field kAnBody = decl::object("body", "the column", "/anemone/body");
const Field kAnPedal = decl::object("pedal_disc", "the foot", "/anemone/pedal_disc");
const Field kAnOral = decl::object("oral_disc", "the top disc", "/anemone/oral_disc");
const Field kAnDiscThickness = decl::length("disc_thickness", "thickness of both discs");
const Field kAnBlend = decl::number(
    "body_blend_exponent",
    "Ricci's exponent joining the discs to the column (2; 1 is the plain sum)", 1.0, 16.0);
const Field kAnTentacles = decl::object("tentacles", "the tentacles", "/anemone/tentacles");
const Field kAnMaterials = decl::object("materials", "the parts' materials", "/anemone/materials");
const Field kAnTranslucency =
    decl::object("translucency", "how light passes through its tissue", "translucency");
const CreatureSection kAnemoneSection{
    "/anemone",
    "the sea anemone (\"preset\": a species file, overridden key by key)",
    {&kAnSpecies, &kAnPosition, &kAnPath, &kAnMatrix, &kAnBody, &kAnPedal, &kAnOral,
     &kAnDiscThickness, &kAnBlend, &kAnTentacles, &kAnMaterials, &kAnTranslucency}};

const Field kBodyLength = decl::length("length", "column length");
const Field kBodyRadius = decl::length("radius", "column radius");
const CreatureSection kBodySection{"/anemone/body", "the column", {&kBodyLength, &kBodyRadius}};

const Field kPedalRadius = decl::length("radius", "pedal disc radius");
const CreatureSection kPedalSection{"/anemone/pedal_disc", "the foot", {&kPedalRadius}};

const Field kOralRadius = decl::length("radius", "oral disc radius");
const Field kOralMouth = decl::length("mouth_radius", "mouth radius");
const CreatureSection kOralSection{
    "/anemone/oral_disc", "the top disc", {&kOralRadius, &kOralMouth}};

const Field kTePattern =
    decl::list(T::Integers, "pattern", "tentacles per cycle, innermost first", 1, 1000);
const Field kTeDivergence = decl::number(
    "divergence_degrees", "angle from one tentacle base to the next (137.5)", 0.0, 360.0);
const Field kTeBaseRadius = decl::list(
    T::Numbers, "base_radius", "tentacle base radius: one (> 0), or one per cycle", 1e-9, 1.0, "m");
const Field kTeLength = decl::length("length", "tentacle length");
const Field kTeTipRadius = decl::length("tip_radius", "tentacle tip radius");
const Field kTeSeed = decl::integer("seed", "random seed", 0.0, kMaxSeed);
const Field kTeNoise =
    decl::number("noise_frequency", "frequency of the tentacles' noise (Hz, 0.3)", 1e-6, 100.0);
const Field kTeLayers = decl::object(
    "layers", "the cycles' rest bends, innermost first (default: the paper's four ranges)",
    "non-empty array of /anemone/tentacles/layers/N", T::Objects);
const CreatureSection kTentaclesSection{"/anemone/tentacles",
                                        "the tentacles",
                                        {&kTePattern, &kTeDivergence, &kTeBaseRadius, &kTeLength,
                                         &kTeTipRadius, &kTeSeed, &kTeNoise, &kTeLayers}};

const Field kLaDirection = decl::choice("direction", "which way the layer's tentacles bend",
                                        {"inward", "outward", "either", "random"});
const Field kLaMin = decl::number(
    "min_degrees", "least rest bend; 0 <= min_degrees <= max_degrees <= 300", {}, {}, N::Required);
const Field kLaMax = decl::number("max_degrees", "largest rest bend", {}, {}, N::Required);
const Field kLaNoiseBend =
    decl::number("noise_bend_degrees", "noise on the bend angle (deg)", 0.0, 90.0);
const Field kLaNoiseDirection =
    decl::number("noise_direction_degrees", "noise on the bend direction (deg)", 0.0, 180.0);
const CreatureSection kLayerSection{
    "/anemone/tentacles/layers/N",
    "one layer of tentacles",
    {&kLaDirection, &kLaMin, &kLaMax, &kLaNoiseBend, &kLaNoiseDirection}};

const Field kMaColumn = decl::object("column", "the column's", "material");
const Field kMaDiscs = decl::object("discs", "the discs'", "material");
const Field kMaTentacles = decl::object("tentacles", "the tentacles'", "material");
const CreatureSection kMaterialsSection{
    "/anemone/materials", "the parts' materials", {&kMaColumn, &kMaDiscs, &kMaTentacles}};

// /starfish
const Field kStSpecies = decl::other(T::Text, "species", "the species' name, for people");
const Field kStArms = decl::integer("arms", "number of arms", 1, 50);
const Field kStArmLength = decl::length("arm_length", "arm length");
const Field kStArmBase = decl::length("arm_base_radius", "arm radius at the disc");
const Field kStArmTip = decl::length("arm_tip_radius", "arm radius at the tip");
const Field kStDisc = decl::length("disc_radius", "central disc radius");
const Field kStThickness = decl::length("thickness", "body thickness");
const Field kStAngles =
    decl::list(T::Numbers, "arm_angles_degrees",
               "each arm's angle about the disc, or a scalar track read at each arm's index",
               -360.0, 720.0, "deg");
const Field kStBumps = decl::object("bumps", "the skin's bumps", "/starfish/bumps");
const Field kStMaterial = decl::object("material", "the skin's material", "material");
const Field kStTexture =
    decl::object("texture", "the skin's mottling", "/starfish/texture, or false for a plain skin");
const Field kStPath =
    decl::other(T::Vec3, "path",
                "the star's centre across the floor, and (y) its lowest point's height above the "
                "floor; the star turns to follow it, arm 0 leading",
                "m", N::Required);
const Field kStHeading = decl::other(T::Scalar, "heading_degrees",
                                     "the star's heading instead of following the path", "deg");
const Field kStNoise =
    decl::object("arm_bend_noise", "each arm's noisy bending", "/starfish/arm_bend_noise");
const Field kStReach = decl::object("reach", "an arm reaching out", "/starfish/reach");
const Field kStTranslucency = decl::object(
    "translucency", "how light passes through its skin (default opaque)", "translucency");
const CreatureSection kStarfishSection{
    "/starfish",
    "the sea star (\"preset\": a species file, overridden key by key)",
    {&kStSpecies, &kStArms, &kStArmLength, &kStArmBase, &kStArmTip, &kStDisc, &kStThickness,
     &kStAngles, &kStBumps, &kStMaterial, &kStTexture, &kStPath, &kStHeading, &kStNoise, &kStReach,
     &kStTranslucency}};

const Field kBuPerArm = decl::integer("per_arm", "bumps per arm", 0, 10000);
const Field kBuRadius = decl::length("radius", "bump radius");
const Field kBuSeed = decl::integer("seed", "random seed", 0.0, kMaxSeed);
const CreatureSection kBumpsSection{
    "/starfish/bumps", "the skin's bumps", {&kBuPerArm, &kBuRadius, &kBuSeed}};

const Field kTxColor =
    decl::list(T::Numbers, "color", "the mottles' linear RGB [r, g, b]", 0.0, 1.0);
const Field kTxSize = decl::length("size", "mottle size");
const Field kTxCoverage = decl::number("coverage", "share of the skin mottled, in [0, 1]", {}, 1.0);
const Field kTxSeed = decl::integer("seed", "random seed", 0.0, kMaxSeed);
const CreatureSection kTextureSection{
    "/starfish/texture", "the skin's mottling", {&kTxColor, &kTxSize, &kTxCoverage, &kTxSeed}};

const Field kNoAmplitude =
    decl::number("amplitude_degrees", "bend amplitude (deg; below 0 is 0)", {}, 90.0);
const Field kNoFrequency = decl::number("frequency", "bend frequency (1/s)", 0.0, {});
const Field kNoSeed = decl::integer("seed", "random seed", 0.0, kMaxSeed);
const Field kNoArms = decl::list(
    T::Integers, "arms", "which arms bend with noise (default all), each < arms", 0.0, 49.0);
const CreatureSection kArmNoiseSection{"/starfish/arm_bend_noise",
                                       "each arm's noisy bending",
                                       {&kNoAmplitude, &kNoFrequency, &kNoSeed, &kNoArms}};

const Field kReArm = decl::integer("arm", "the arm that lifts to touch the tentacles, < arms", 0.0,
                                   49.0, N::Required);
const Field kReDegrees =
    decl::other(T::Scalar, "degrees", "the reaching arm's bend", "deg", N::Required);
const CreatureSection kReachSection{
    "/starfish/reach", "an arm reaching out", {&kReArm, &kReDegrees}};

/// A layer of /anemone/tentacles/layers: its direction and its range of angles.
TentacleLayer readTentacleLayer(const Json& v, const std::string& pointer, DiagnosticSink& sink) {
    FieldReader lr(v, pointer, sink, kLayerSection.fields);
    TentacleLayer layer;
    if (auto dir = lr.string(kLaDirection)) {
        // The directions in the order of kLaDirection's choices.
        constexpr TentacleLayer::Direction kDirections[] = {
            TentacleLayer::Direction::Inward, TentacleLayer::Direction::Outward,
            TentacleLayer::Direction::Either, TentacleLayer::Direction::Random};
        const auto& names = kLaDirection.choices;
        const size_t i = size_t(std::find(names.begin(), names.end(), *dir) - names.begin());
        if (i < names.size())
            layer.direction = kDirections[i];
        else
            sink.error(lr.pointerOf(kLaDirection),
                       "expected " + choiceList(kLaDirection, true) + ", got \"" + *dir + "\"");
    }
    if (auto lo = lr.number(kLaMin)) layer.minDegrees = *lo;
    if (auto hi = lr.number(kLaMax)) layer.maxDegrees = *hi;
    if (auto x = lr.number(kLaNoiseBend)) layer.noiseBendDegrees = *x;
    if (auto x = lr.number(kLaNoiseDirection)) layer.noiseDirectionDegrees = *x;
    if (!(layer.minDegrees >= 0.0 && layer.minDegrees <= layer.maxDegrees &&
          layer.maxDegrees <= 300.0))
        sink.error(lr.pointer(), "expected 0 <= min_degrees <= max_degrees <= 300");
    lr.finish();
    return layer;
}

/// /anemone/tentacles: their pattern, sizes, noise and layers.
void readTentacles(const Json& t, const std::string& pointer, DiagnosticSink& sink,
                   AnemoneSpecies& s) {
    FieldReader tr(t, pointer, sink, kTentaclesSection.fields);
    if (auto pattern = tr.numbers(kTePattern)) {
        s.tentacles.pattern.clear();
        for (double n : *pattern) s.tentacles.pattern.push_back(int(n));
    }
    if (auto d = tr.number(kTeDivergence)) s.tentacles.divergenceDegrees = *d;
    if (tr.has(kTeBaseRadius)) {
        if (tr.get(kTeBaseRadius)->is_number()) {
            // One radius for every cycle: a length > 0, not the declared list's range.
            if (auto x = tr.json().number(kTeBaseRadius.name, false, 0.0))
                s.tentacles.baseRadius = {*x};
        } else if (auto radii = tr.numbers(kTeBaseRadius)) {
            s.tentacles.baseRadius = *radii;
        }
    }
    readLength(tr, kTeLength, s.tentacleLength);
    readLength(tr, kTeTipRadius, s.tentacleTipRadius);
    if (auto seed = tr.integer(kTeSeed)) s.seed = uint64_t(*seed);
    if (auto f = tr.number(kTeNoise)) s.noiseFrequency = *f;
    if (const Json* layers = tr.get(kTeLayers)) {
        const std::string lp = tr.pointerOf(kTeLayers);
        if (!layers->is_array() || layers->empty()) {
            sink.error(lp,
                       "expected a non-empty array of layers, got " + describeJsonType(*layers));
        } else {
            s.layers.clear();
            for (size_t i = 0; i < layers->size(); ++i)
                s.layers.push_back(
                    readTentacleLayer((*layers)[i], lp + "/" + std::to_string(i), sink));
        }
    }
    tr.finish();
}

/// The anemone's column: /anemone/body, /anemone/pedal_disc and /anemone/oral_disc.
void readColumn(FieldReader& r, DiagnosticSink& sink, AnemoneSpecies& s) {
    if (const Json* b = r.object(kAnBody)) {
        FieldReader br(*b, r.pointerOf(kAnBody), sink, kBodySection.fields);
        readLength(br, kBodyLength, s.bodyLength);
        readLength(br, kBodyRadius, s.bodyRadius);
        br.finish();
    }
    if (const Json* d = r.object(kAnPedal)) {
        FieldReader dr(*d, r.pointerOf(kAnPedal), sink, kPedalSection.fields);
        readLength(dr, kPedalRadius, s.pedalDiscRadius);
        dr.finish();
    }
    if (const Json* d = r.object(kAnOral)) {
        FieldReader dr(*d, r.pointerOf(kAnOral), sink, kOralSection.fields);
        readLength(dr, kOralRadius, s.oralDiscRadius);
        readLength(dr, kOralMouth, s.mouthRadius);
        dr.finish();
    }
}

void readAnemone(const Json& v, TrackReader& tracks, DiagnosticSink& sink, CreatureScene& c) {
    const std::string p = "/anemone";
    FieldReader r(v, p, sink, kAnemoneSection.fields);
    if (!v.is_object()) return;
    AnemoneSpecies s;
    s.layers = AnemoneSpecies::defaultLayers();
    if (auto name = r.string(kAnSpecies)) c.anemoneSpecies = *name;
    if (auto pos = readPoint(r, kAnPosition)) c.anemonePosition = *pos;
    if (const Json* path = r.get(kAnPath)) c.anemonePath = tracks.vec3(*path, r.pointerOf(kAnPath));
    if (const Json* m = r.get(kAnMatrix))
        c.anemoneMatrix = tracks.matrix(*m, r.pointerOf(kAnMatrix));
    readColumn(r, sink, s);
    readLength(r, kAnDiscThickness, s.discThickness);
    if (auto n = r.number(kAnBlend)) s.bodyBlendExponent = *n;
    if (const Json* t = r.object(kAnTentacles))
        readTentacles(*t, r.pointerOf(kAnTentacles), sink, s);
    if (const Json* m = r.object(kAnMaterials)) {
        FieldReader mr(*m, r.pointerOf(kAnMaterials), sink, kMaterialsSection.fields);
        readMaterial(mr, kMaColumn, s.column);
        readMaterial(mr, kMaDiscs, s.discs);
        readMaterial(mr, kMaTentacles, s.tentacleMaterial);
        mr.finish();
    }
    readTranslucency(r, kAnTranslucency, s.translucency);
    r.finish();
    if (!sink.empty()) return;
    try {
        c.anemone.emplace(s);
    } catch (const ValueError& e) {
        const bool placement = std::string(e.what()).rfind("phyllotaxis", 0) == 0;
        sink.error(placement ? p + "/tentacles" : p, e.what());
    }
}

/// The starfish's "bumps" section.
void readStarfishBumps(FieldReader& r, DiagnosticSink& sink, StarfishSpecies& s) {
    const Json* b = r.object(kStBumps);
    if (!b) return;
    FieldReader br(*b, r.pointerOf(kStBumps), sink, kBumpsSection.fields);
    if (auto n = br.integer(kBuPerArm)) s.bumpsPerArm = int(*n);
    readLength(br, kBuRadius, s.bumpRadius);
    if (auto seed = br.integer(kBuSeed)) s.seed = uint64_t(*seed);
    br.finish();
}

/// The skin's mottling: a "texture" object, or false for a plain skin.
void readStarfishTexture(FieldReader& r, DiagnosticSink& sink, StarfishSpecies& s) {
    const Json* tx = r.get(kStTexture);
    if (!tx) return;
    if (tx->is_boolean() && !tx->get<bool>()) {
        s.mottled = false;
        return;
    }
    const Json* t = r.object(kStTexture);
    if (!t) return;
    FieldReader tr(*t, r.pointerOf(kStTexture), sink, kTextureSection.fields);
    if (auto c = tr.numbers(kTxColor)) {
        if (c->size() == 3)
            s.mottleColor = Vec3((*c)[0], (*c)[1], (*c)[2]);
        else
            sink.error(tr.pointerOf(kTxColor), "expected [r, g, b] in [0, 1]");
    }
    readLength(tr, kTxSize, s.mottleSize);
    if (auto x = tr.number(kTxCoverage)) {
        if (*x >= 0.0)
            s.mottleCoverage = *x;
        else
            sink.error(tr.pointerOf(kTxCoverage), "expected a number in [0, 1]");
    }
    if (auto seed = tr.integer(kTxSeed)) s.mottleSeed = uint64_t(*seed);
    tr.finish();
}

/// The star's path, and its heading: a scalar track, or along the path by default.
void readStarfishMotion(FieldReader& r, TrackReader& tracks, DiagnosticSink& sink,
                        CreatureScene& c) {
    if (const Json* path = r.get(kStPath))
        c.starfishPath = tracks.vec3(*path, r.pointerOf(kStPath));
    else
        sink.error(r.pointerOf(kStPath), "required: the star's path (a vector track)");
    if (const Json* h = r.get(kStHeading)) {
        if (ScalarTrack heading = tracks.scalar(*h, r.pointerOf(kStHeading)))
            c.starfishOrientation = std::make_shared<RotateTrack>(
                std::make_shared<ConstantTrack<Vec3>>(Vec3(0, 1, 0)), heading);
    } else if (c.starfishPath) {
        c.starfishOrientation = std::make_shared<FollowPathTrack>(c.starfishPath, Vec3(0, 1, 0), 0);
    }
}

/// What bends the arms: each arm's own noise ("noise", on the arms it lists, all by default),
/// and the reaching arm's track ("reach").
struct ArmBendSettings {
    NoiseSettings noise;
    std::vector<int> bentArms;
    int reachArm = -1;
    ScalarTrack reach;
};

ArmBendSettings readArmBends(FieldReader& r, TrackReader& tracks, DiagnosticSink& sink, int arms) {
    ArmBendSettings a;
    for (int i = 0; i < arms; ++i) a.bentArms.push_back(i);
    a.noise.amplitude = 4.0;
    a.noise.frequency = 0.3;
    a.noise.seed = 11;
    if (const Json* b = r.object(kStNoise)) {
        FieldReader nr(*b, r.pointerOf(kStNoise), sink, kArmNoiseSection.fields);
        if (auto amplitude = nr.number(kNoAmplitude)) a.noise.amplitude = std::max(0.0, *amplitude);
        if (auto f = nr.number(kNoFrequency)) a.noise.frequency = *f;
        if (auto seed = nr.integer(kNoSeed)) a.noise.seed = uint64_t(*seed);
        if (auto listed = nr.numbers(kNoArms, arms - 1)) {
            a.bentArms.clear();
            for (double arm : *listed) a.bentArms.push_back(int(arm));
        }
        nr.finish();
    }
    if (const Json* re = r.object(kStReach)) {
        FieldReader rr(*re, r.pointerOf(kStReach), sink, kReachSection.fields);
        if (auto arm = rr.integer(kReArm, arms - 1)) a.reachArm = int(*arm);
        if (const Json* d = rr.get(kReDegrees))
            a.reach = tracks.scalar(*d, rr.pointerOf(kReDegrees));
        else
            sink.error(rr.pointerOf(kReDegrees),
                       "required: the reaching arm's bend (a scalar track)");
        rr.finish();
    }
    return a;
}

/// Each arm's bend track: its own noise (seeded by its index), plus the reach on its arm.
std::vector<ScalarTrack> armBendTracks(const ArmBendSettings& a, int arms) {
    std::vector<ScalarTrack> bends;
    for (int i = 0; i < arms; ++i) {
        NoiseSettings armNoise = a.noise;
        armNoise.seed = a.noise.seed * 31 + uint64_t(i);
        if (std::find(a.bentArms.begin(), a.bentArms.end(), i) == a.bentArms.end())
            armNoise.amplitude = 0.0;
        ScalarTrack bend = std::make_shared<NoiseTrack<double>>(armNoise, 0.0);
        if (i == a.reachArm && a.reach)
            bend = std::make_shared<CombineTrack<double, double, double>>(CombineOp::Add, bend,
                                                                          a.reach);
        bends.push_back(bend);
    }
    return bends;
}

void readStarfish(const Json& v, TrackReader& tracks, DiagnosticSink& sink, CreatureScene& c) {
    const std::string p = "/starfish";
    FieldReader r(v, p, sink, kStarfishSection.fields);
    if (!v.is_object()) return;
    StarfishSpecies s;
    if (auto name = r.string(kStSpecies)) c.starfishSpecies = *name;
    if (auto n = r.integer(kStArms)) s.arms = int(*n);
    readLength(r, kStArmLength, s.armLength);
    readLength(r, kStArmBase, s.armBaseRadius);
    readLength(r, kStArmTip, s.armTipRadius);
    readLength(r, kStDisc, s.discRadius);
    readLength(r, kStThickness, s.thickness);
    // The arms' angles: an array, or a scalar track (the paper's data track) read at each arm's
    // index, 0 to arms - 1.
    ScalarTrack armAngles;
    if (const Json* a = r.get(kStAngles); a && a->is_object()) {
        armAngles = tracks.scalar(*a, r.pointerOf(kStAngles));
    } else if (auto angles = r.numbers(kStAngles)) {
        s.armAnglesDegrees = *angles;
    }
    readStarfishBumps(r, sink, s);
    readMaterial(r, kStMaterial, s.skin);
    readStarfishTexture(r, sink, s);
    readTranslucency(r, kStTranslucency, s.translucency);
    readStarfishMotion(r, tracks, sink, c);
    const ArmBendSettings bends = readArmBends(r, tracks, sink, s.arms);
    r.finish();
    if (!sink.empty()) return;
    if (armAngles)
        for (int i = 0; i < s.arms; ++i) s.armAnglesDegrees.push_back(armAngles->at(double(i)));
    for (const ScalarTrack& bend : armBendTracks(bends, s.arms)) c.armBends.push_back(bend);
    try {
        c.starfish.emplace(s);
    } catch (const ValueError& e) {
        sink.error(p, e.what());
    }
}

/// The phases in the order of kPhPhase's choices.
constexpr Phase kPhases[] = {Phase::InitialResponse, Phase::Elongation, Phase::Detachment,
                             Phase::Swimming, Phase::Recovery};

// /response
const Field kReLatency =
    decl::number("latency", "seconds from a contact to the response, >= 0 (5)", {}, 3600.0);
const Field kReThreshold = decl::number(
    "contact_threshold", "both fields reach it at a common point: the surfaces touch", 0.0, 1.0);
const Field kReStep = decl::number(
    "contact_step", "seconds between contact tests (default: one frame, at most 0.1)", 0.0, 10.0);
const Field kRePhases = decl::object(
    "phases", "the phases, in order (default: the paper's five, lasting 4, 4, 2.5, 8, 8 s)",
    "array of at most 64 /response/phases/N", T::Objects);
const Field kReTracks =
    decl::object("tracks", "pose channels keyed by the scene, each replacing the phases' values",
                 "/response/tracks");
const CreatureSection kResponseSection{
    "/response",
    "the anemone's escape response to the star",
    {&kReLatency, &kReThreshold, &kReStep, &kRePhases, &kReTracks}};

/// A channel of the response's pose: a scalar track in (above, max] or [min, max] wherever the
/// scene samples it.
Field channel(const char* name, const char* doc, std::optional<double> above,
              std::optional<double> min, std::optional<double> max, const char* unit = "") {
    return {name, T::Scalar, N::Optional, doc, "", above, min, max, {}, unit};
}

const Field kRtClosure = channel("closure", "0 open .. 1 oral disc closed", {}, 0.0, 1.0);
const Field kRtWithdrawal =
    channel("withdrawal", "0 out .. 1 tentacles inside the oral disc", {}, 0.0, 1.0);
const Field kRtStretch = channel("stretch", "column length factor", 0.0, {}, 10.0);
const Field kRtRadial = channel("radial_scale", "column radius factor", 0.0, {}, 10.0);
const Field kRtDisc = channel("oral_disc_scale", "oral disc diameter factor", 0.2, {}, 10.0);
const Field kRtTentacles = channel("tentacle_length", "tentacle length factor", {}, 0.0, 10.0);
const Field kRtPedal = channel("pedal_scale", "pedal disc diameter factor", 0.0, {}, 10.0);
const Field kRtDome = channel("pedal_dome", "lift of the pedal disc's margin", {}, 0.0, 1.0, "m");
const Field kRtOffsetX = channel("offset_x", "the pedal disc's centre from the anemone's position",
                                 {}, -10.0, 10.0, "m");
const Field kRtOffsetY =
    channel("offset_y", "the same, upward (the jerk, a push's lift, lying on its side)", {}, -10.0,
            10.0, "m");
const Field kRtOffsetZ = channel("offset_z", "the same along z", {}, -10.0, 10.0, "m");
const Field kRtSpin = channel("spin_degrees", "turn about the body's axis", {}, {}, {}, "deg");
const Field kRtBend =
    channel("bend_degrees", "bend of the column over its middle", {}, -180.0, 180.0, "deg");
const Field kRtBendDirection =
    channel("bend_direction_degrees", "side it bends toward, about +Y from +X", {}, {}, {}, "deg");
const Field kRtFall = channel("fall_degrees", "tilt about the scene's Z axis through the foot", {},
                              -180.0, 180.0, "deg");
const Field kRtNoise =
    channel("tentacle_noise", "factor on the tentacles' noise (0: still)", {}, 0.0, 10.0);

/// Each channel's field, in ResponseChannel's order.
const Field* const kChannelFields[kResponseChannels] = {
    &kRtClosure, &kRtWithdrawal,    &kRtStretch, &kRtRadial,  &kRtDisc,    &kRtTentacles,
    &kRtPedal,   &kRtDome,          &kRtOffsetX, &kRtOffsetY, &kRtOffsetZ, &kRtSpin,
    &kRtBend,    &kRtBendDirection, &kRtFall,    &kRtNoise};
const CreatureSection kResponseTracksSection{
    "/response/tracks",
    "the response's pose channels: a scalar track keying one replaces the phases' values of it "
    "(`blobflow tracks` lists and plots every channel, keyed or not)",
    {std::begin(kChannelFields), std::end(kChannelFields)}};

/// The pointer under which channel k's track is listed (`blobflow tracks`).
std::string channelPointer(size_t k) { return "/response/tracks/" + kChannelFields[k]->name; }

/// /response/tracks: each keyed channel's track, into `out`; an unknown name is refused with the
/// names expected.
void readChannelTracks(FieldReader& parent, TrackReader& tracks,
                       std::array<ScalarTrack, kResponseChannels>& out) {
    const Json* v = parent.object(kReTracks);
    if (!v) return;
    FieldReader r(*v, parent.pointerOf(kReTracks), parent.sink(), kResponseTracksSection.fields);
    for (size_t k = 0; k < kResponseChannels; ++k)
        if (const Json* track = r.get(*kChannelFields[k]))
            out[k] =
                tracks.scalar(*track, r.pointerOf(*kChannelFields[k]), kChannelFields[k]->range());
    std::string names;
    for (const Field* f : kChannelFields) names += (names.empty() ? "" : ", ") + f->name;
    for (auto it = v->begin(); it != v->end(); ++it) {
        const bool known = std::any_of(std::begin(kChannelFields), std::end(kChannelFields),
                                       [&](const Field* f) { return f->name == it.key(); });
        if (!known)
            r.sink().error(r.json().pointerOf(it.key()),
                           "unknown channel; expected one of " + names);
    }
}

const Field kPhPhase =
    decl::choice("phase", "which phase",
                 {"initial_response", "elongation", "detachment", "swimming", "recovery"});
const Field kPhDuration = decl::number("duration", "seconds", 0.0, 3600.0, N::Required);
const Field kPhIntensity = decl::number("intensity", "how strongly", 0.0, 10.0);
const CreatureSection kPhaseSection{"/response/phases/N",
                                    "one phase (with the fields of its kind below)",
                                    {&kPhPhase, &kPhDuration, &kPhIntensity}};

const Field kElVolume = decl::number("volume_gain", "relative volume gained", -0.9, 2.0);
const Field kElStretch = decl::number("stretch", "column stretch factor", 0.2, 5.0);
const Field kElGrowth = decl::number("tentacle_growth", "tentacle length factor", 0.1, 5.0);
const Field kElDisc = decl::number("disc_growth", "oral disc diameter factor", 0.2, 5.0);
const CreatureSection kElongationSection{"/response/phases/N (elongation)",
                                         "the column stretches",
                                         {&kElVolume, &kElStretch, &kElGrowth, &kElDisc}};

const Field kDePedal = decl::number("pedal_shrink", "pedal disc scale", 0.2, 1.0);
const Field kDeDome = decl::number("dome_height", "height of the pedal disc's dome (m)", 0.0, 1.0);
const Field kDeJerk = decl::number("jerk_height", "height of the upward jerk (m)", {}, 10.0);
const Field kDeSpins = decl::number("spins", "turns about the axis while detaching", {}, 100.0);
const CreatureSection kDetachmentSection{"/response/phases/N (detachment)",
                                         "the foot lets go",
                                         {&kDePedal, &kDeDome, &kDeJerk, &kDeSpins}};

const Field kSwFlexions = decl::integer("flexions", "swimming flexions", 0, 1000);
const Field kSwBend = decl::number("bend_degrees", "bend of each flexion", {}, 180.0);
const Field kSwWhirlTurns = decl::number("whirl_turns", "turns of the whirl", 0.0, 100.0);
const Field kSwWhirlSeconds = decl::number("whirl_seconds", "seconds of the whirl", 0.0, 3600.0);
const Field kSwFast = decl::number("fast_fraction", "share of a flexion that is fast", 0.01, 0.99);
const Field kSwVigour = decl::number("vigour_stretch", "stretch with vigour", 0.0, 5.0);
const Field kSwDrift = decl::other(T::Point, "drift", "drift over the phase", "m");
const Field kSwVariation =
    decl::number("variation", "relative spread of intervals and bends", {}, 0.9);
const Field kSwPlane = decl::number("plane_degrees", "spread of the bending planes", {}, 80.0);
const Field kSwSink = decl::number("sink_height", "lift of a push, sunk back (m)", {}, 1.0);
const CreatureSection kSwimmingSection{
    "/response/phases/N (swimming)",
    "the body flexes and swims",
    {&kSwFlexions, &kSwBend, &kSwWhirlTurns, &kSwWhirlSeconds, &kSwFast, &kSwVigour, &kSwDrift,
     &kSwVariation, &kSwPlane, &kSwSink}};

const Field kRcFall = decl::number("fall_degrees", "tilt of the fall", {}, 180.0);
const Field kRcFallSeconds = decl::number("fall_seconds", "seconds of the fall", 0.0, 3600.0);
const Field kRcInert = decl::number("inert_seconds", "seconds lying inert", 0.0, 3600.0);
const CreatureSection kRecoverySection{"/response/phases/N (recovery)",
                                       "the anemone falls and rests",
                                       {&kRcFall, &kRcFallSeconds, &kRcInert}};

/// The member of PhaseSettings a phase field sets: a number, an integer or a point. Made
/// implicitly from the member pointer, so that a table lists bare members.
struct PhaseMember {
    PhaseMember(double PhaseSettings::*m) : number(m) {}
    PhaseMember(int PhaseSettings::*m) : integer(m) {}
    PhaseMember(Vec3 PhaseSettings::*m) : point(m) {}
    double PhaseSettings::*number = nullptr;
    int PhaseSettings::*integer = nullptr;
    Vec3 PhaseSettings::*point = nullptr;
};

/// A kind of phase: its section (the fields it reads besides kPhaseSection's, in reading order)
/// and the member each of those fields sets, in the same order.
struct PhaseKind {
    Phase phase;
    const CreatureSection* section;
    std::vector<PhaseMember> members;
};

using PS = PhaseSettings;
const PhaseKind kPhaseKinds[] = {
    {Phase::Elongation,
     &kElongationSection,
     {&PS::volumeGain, &PS::stretch, &PS::tentacleGrowth, &PS::discGrowth}},
    {Phase::Detachment,
     &kDetachmentSection,
     {&PS::pedalShrink, &PS::domeHeight, &PS::jerkHeight, &PS::spins}},
    {Phase::Swimming,
     &kSwimmingSection,
     {&PS::flexions, &PS::bendDegrees, &PS::whirlTurns, &PS::whirlSeconds, &PS::fastFraction,
      &PS::vigourStretch, &PS::drift, &PS::variation, &PS::planeDegrees, &PS::sinkHeight}},
    {Phase::Recovery, &kRecoverySection, {&PS::fallDegrees, &PS::fallSeconds, &PS::inertSeconds}},
};

/// Reads the field into its member of the phase, where the phase's JSON has it.
void readPhaseField(FieldReader& fr, const Field& f, const PhaseMember& m, PhaseSettings& ph) {
    if (m.integer) {
        if (auto x = fr.integer(f)) ph.*m.integer = int(*x);
    } else if (m.point) {
        if (auto x = readPoint(fr, f)) ph.*m.point = *x;
    } else if (auto x = fr.number(f)) {
        ph.*m.number = *x;
    }
}

/// Reads the fields of the phase's kind (none for the initial response).
void readPhaseFields(FieldReader& fr, PhaseSettings& ph) {
    for (const PhaseKind& kind : kPhaseKinds) {
        if (kind.phase != ph.phase) continue;
        const std::vector<const Field*>& fields = kind.section->fields;
        assert(fields.size() == kind.members.size());
        fr.allowAll(fields);
        for (size_t i = 0; i < fields.size(); ++i)
            readPhaseField(fr, *fields[i], kind.members[i], ph);
    }
}

ResponseSettings readResponse(const Json* v, TrackReader& tracks, DiagnosticSink& sink,
                              double& threshold, double& step) {
    ResponseSettings out;
    out.phases = ResponseSettings::defaultPhases();
    if (!v) return out;
    FieldReader r(*v, "/response", sink, kResponseSection.fields);
    if (auto l = r.number(kReLatency)) {
        if (*l >= 0.0)
            out.latency = *l;
        else
            sink.error(r.pointerOf(kReLatency), "expected seconds >= 0");
    }
    if (auto t = r.number(kReThreshold)) threshold = *t;
    if (auto s = r.number(kReStep)) step = *s;
    if (const Json* phases = r.get(kRePhases)) {
        const std::string pp = r.pointerOf(kRePhases);
        if (!phases->is_array()) {
            sink.error(pp, "expected an array of phases, got " + describeJsonType(*phases));
        } else {
            out.phases.clear();
            if (phases->size() > 64)  // each frame's pose walks them
                sink.error(pp, "expected at most 64 phases, got " + std::to_string(phases->size()));
            for (size_t i = 0; i < phases->size() && i < 64; ++i) {
                FieldReader fr((*phases)[i], pp + "/" + std::to_string(i), sink,
                               kPhaseSection.fields);
                PhaseSettings ph;
                if (auto name = fr.string(kPhPhase)) {
                    const auto& names = kPhPhase.choices;
                    const size_t k =
                        size_t(std::find(names.begin(), names.end(), *name) - names.begin());
                    if (k < names.size()) {
                        ph.phase = kPhases[k];
                    } else {
                        std::string known;
                        for (const std::string& n : names) known += n + ", ";
                        sink.error(fr.pointerOf(kPhPhase),
                                   "expected one of " + known + "got \"" + *name + "\"");
                    }
                }
                if (auto d = fr.number(kPhDuration)) ph.duration = *d;
                if (auto x = fr.number(kPhIntensity)) ph.intensity = *x;
                readPhaseFields(fr, ph);
                fr.finish();
                out.phases.push_back(ph);
            }
        }
    }
    readChannelTracks(r, tracks, out.tracks);
    r.finish();
    return out;
}

// /floor
const Field kFlHeight = {"height", T::Number, N::Optional, "the floor's height (y; 0)",
                         "",       {},        -1000.0,     1000.0,
                         {},       "m"};
const Field kFlSize =
    decl::length("size",
                 "side of the square exported as the floor, centred below the anemone "
                 "(unset: the ground both creatures cover over the shot, 5 cm wider)");
const Field kFlMaterial = decl::object("material", "the floor's material", "material");
const CreatureSection kFloorSection{
    "/floor", "the sea floor: a plane the creatures rest on", {&kFlHeight, &kFlSize, &kFlMaterial}};

void readFloor(const Json& v, DiagnosticSink& sink, SeaFloor& floor) {
    FieldReader r(v, "/floor", sink, kFloorSection.fields);
    if (!v.is_object()) return;
    if (auto x = r.number(kFlHeight)) floor.height = *x;
    if (auto x = r.number(kFlSize)) floor.size = *x;
    readMaterial(r, kFlMaterial, floor.material);
    r.finish();
}

/// Every section, in reading order, for the listing.
const CreatureSection* const kCreatureSections[] = {
    &kAnemoneSection,        &kBodySection,       &kPedalSection,     &kOralSection,
    &kTentaclesSection,      &kLayerSection,      &kMaterialsSection, &kMaterialSection,
    &kTranslucencySection,   &kStarfishSection,   &kBumpsSection,     &kTextureSection,
    &kArmNoiseSection,       &kReachSection,      &kResponseSection,  &kPhaseSection,
    &kElongationSection,     &kDetachmentSection, &kSwimmingSection,  &kRecoverySection,
    &kResponseTracksSection, &kFloorSection};

/// The creatures' sections without the fields that animate them (the placements' tracks, the
/// star's heading and arm bends): those reach a frame only through the poses that its key holds
/// (CreatureScene::poseKey), so that an edit of them keeps the frames it leaves as they were.
Json withoutAnimation(Json sections) {
    if (sections.contains("anemone"))
        for (const Field* f : {&kAnPath, &kAnMatrix}) sections["anemone"].erase(f->name);
    if (sections.contains("starfish"))
        for (const Field* f : {&kStPath, &kStHeading, &kStNoise, &kStReach})
            sections["starfish"].erase(f->name);
    return sections;
}

}  // namespace

std::vector<const CreatureSection*> creatureSections() {
    return {std::begin(kCreatureSections), std::end(kCreatureSections)};
}

std::shared_ptr<CreatureScene> readCreatures(const Json& root, const std::string& sceneFile,
                                             TrackReader& tracks, DiagnosticSink& sink, double t0,
                                             double t1, double fps) {
    auto c = std::make_shared<CreatureScene>();
    const bool hadErrors = !sink.empty();
    Json sections = Json::object();
    if (root.contains("anemone")) {
        sections["anemone"] = withPreset(root["anemone"], "/anemone", sceneFile, sink);
        readAnemone(sections["anemone"], tracks, sink, *c);
    }
    if (root.contains("starfish")) {
        sections["starfish"] = withPreset(root["starfish"], "/starfish", sceneFile, sink);
        readStarfish(sections["starfish"], tracks, sink, *c);
    }
    if (root.contains("floor")) {
        sections["floor"] = root["floor"];
        readFloor(root["floor"], sink, c->floor);
    }
    c->sectionsHash = contentHash(withoutAnimation(sections).dump());
    double step = std::min(0.1, 1.0 / fps);  // bisection then finds the contact to step / 64
    const Json* response = root.contains("response") ? &root["response"] : nullptr;
    ResponseSettings settings = readResponse(response, tracks, sink, c->contactThreshold, step);
    if (!sink.empty() || hadErrors) return nullptr;
    if (c->anemone) {
        // The contact search's work, capped (README, "Limits"): each step tests every tentacle
        // against every arm of the star (none without a star: the steps still cost a pose).
        const ContactWork work{t1 - t0, c->anemone->species().tentacles.pattern,
                               c->starfish ? c->starfish->species().arms : 0};
        const bool given = response && response->is_object() && response->contains("contact_step");
        if (!given) step = std::max(step, work.smallestStep());  // long shots: coarser steps
        if (auto problem = work.problem(step)) {
            sink.error(given ? "/response/contact_step" : "/frames", *problem);
            return nullptr;
        }
        c->contactSteps = work.steps(step);
        c->contactWork = work.work(step);
    }
    if (c->anemone) {
        try {
            c->respond(settings, t0, t1, step);
        } catch (const ValueError& e) {
            sink.error(response ? "/response" : "/anemone", e.what());
            return nullptr;
        }
        // Every channel of the response, keyed or not, for `blobflow tracks` (the tracks hold
        // the creatures, whose response they read).
        const std::shared_ptr<const EscapeResponse> simulated(c, c->response.get());
        for (size_t k = 0; k < kResponseChannels; ++k)
            tracks.record(channelPointer(k),
                          AnyTrack{channelTrack(simulated, ResponseChannel(k)), nullptr, nullptr});
    }
    return c;
}

}  // namespace blobflow
