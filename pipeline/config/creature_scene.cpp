#include "pipeline/config/creature_scene.h"

#include "core/atomic_file.h"
#include "core/config_error.h"
#include "core/io_error.h"
#include "core/value_error.h"
#include "nodes/operators/blends.h"
#include "nodes/tracks/noise_track.h"
#include "pipeline/config/load_limits.h"
#include "pipeline/config/track_reader.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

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
// Each field of a section is a Field: its name, what it takes (with its range) and its doc. The
// readers below read a field only through its declaration, and only from its own section's
// table (FieldReader checks it), so a name is written once and `blobflow nodes` lists exactly
// what is read.

enum class FieldKind { Length, Number, Integer, Text, Vector, Numbers, Integers, Object, Other };

struct Field {
    const char* name;
    FieldKind kind;
    const char* doc;
    std::optional<double> lo = std::nullopt;  ///< Number: exclusive minimum; others: inclusive
    std::optional<double> hi = std::nullopt;  ///< inclusive maximum
    bool required = false;
    const char* takes = nullptr;  ///< what an Object or Other field takes, for the listing
};

struct Section {
    const char* pointer;
    const char* doc;
    std::vector<const Field*> fields;
};

/// Reads one JSON object of a section: each read names a Field of that section.
class FieldReader {
public:
    FieldReader(const Json& object, std::string pointer, DiagnosticSink& sink,
                const Section& section)
        : mReader(object, std::move(pointer), sink), mSections{&section} {}

    /// Reads the fields of another section from the same object too (a phase's own fields).
    void also(const Section& section) { mSections.push_back(&section); }

    JsonObjectReader& json() { return mReader; }
    DiagnosticSink& sink() { return mReader.sink(); }
    const std::string& pointer() const { return mReader.pointer(); }
    std::string pointerOf(const Field& f) const { return mReader.pointerOf(declared(f).name); }
    bool has(const Field& f) const { return mReader.has(declared(f).name); }
    const Json* get(const Field& f) { return mReader.get(declared(f).name); }
    const Json* object(const Field& f) { return mReader.object(declared(f).name, f.required); }
    std::optional<std::string> string(const Field& f) {
        return mReader.string(declared(f).name, f.required);
    }
    std::optional<double> number(const Field& f) {
        return mReader.number(declared(f).name, f.required, f.lo, f.hi);
    }
    /// An integer field; `hi` replaces the declared maximum where it depends on the scene.
    std::optional<long long> integer(const Field& f, std::optional<double> hi = std::nullopt) {
        const auto whole = [](std::optional<double> x) {
            return x ? std::optional<long long>(static_cast<long long>(*x)) : std::nullopt;
        };
        return mReader.integer(declared(f).name, f.required, whole(f.lo), whole(hi ? hi : f.hi));
    }
    /// A positive length (metres) into `out` if present.
    void length(const Field& f, double& out) {
        if (auto x = mReader.number(declared(f).name, false, 0.0)) out = *x;
    }
    std::optional<Vec3> vec3(const Field& f);
    /// An array of numbers in the field's [lo, hi] (`hi` replacing it where given).
    std::optional<std::vector<double>> numbers(const Field& f,
                                               std::optional<double> hi = std::nullopt);
    void finish() { mReader.finish(); }

private:
    /// @throw std::logic_error for a field of another section (a bug: it would not be listed).
    const Field& declared(const Field& f) const {
        for (const Section* s : mSections)
            if (std::find(s->fields.begin(), s->fields.end(), &f) != s->fields.end()) return f;
        throw std::logic_error(std::string("creature field ") + f.name + " is not declared in " +
                               mSections.front()->pointer);
    }

    JsonObjectReader mReader;
    std::vector<const Section*> mSections;
};

std::optional<Vec3> FieldReader::vec3(const Field& f) {
    const Json* v = get(f);
    if (!v) return std::nullopt;
    if (!v->is_array() || v->size() != 3 || !(*v)[0].is_number() || !(*v)[1].is_number() ||
        !(*v)[2].is_number()) {
        sink().error(pointerOf(f), "expected [x, y, z], got " + describeJsonType(*v));
        return std::nullopt;
    }
    return Vec3((*v)[0].get<double>(), (*v)[1].get<double>(), (*v)[2].get<double>());
}

/// An array of numbers each within [lo, hi]; integers only when `integers`.
std::optional<std::vector<double>> FieldReader::numbers(const Field& f,
                                                        std::optional<double> hiOverride) {
    const Json* v = get(f);
    if (!v) return std::nullopt;
    const bool integers = f.kind == FieldKind::Integers;
    const double lo = *f.lo, hi = hiOverride ? *hiOverride : *f.hi;
    char range[96];
    std::snprintf(range, sizeof range, " in [%g, %g]", lo, hi);
    const std::string what = std::string(integers ? "integers" : "numbers") + range;
    if (!v->is_array() || v->empty()) {
        sink().error(pointerOf(f),
                     "expected a non-empty array of " + what + ", got " + describeJsonType(*v));
        return std::nullopt;
    }
    std::vector<double> out;
    for (size_t i = 0; i < v->size(); ++i) {
        const Json& x = (*v)[i];
        const bool ok = (integers ? x.is_number_integer() : x.is_number()) &&
                        x.get<double>() >= lo && x.get<double>() <= hi;
        if (!ok) {
            sink().error(pointerOf(f) + "/" + std::to_string(i),
                         "expected one of " + what + ", got " + describeJsonType(x));
            return std::nullopt;
        }
        out.push_back(x.get<double>());
    }
    return out;
}

constexpr double kMaxSeed = double(1LL << 53);

// /.../material (the anemone's materials/*, the star's material)
const Field kMatColor{"color", FieldKind::Numbers, "linear RGB [r, g, b]", 0.0, 1.0};
const Field kMatRoughness{"roughness", FieldKind::Number, "in [0, 1]", std::nullopt, 1.0};
const Section kMaterialSection{
    "material", "a material: {\"color\", \"roughness\"}", {&kMatColor, &kMatRoughness}};

void readMaterial(FieldReader& parent, const Field& key, Material& m) {
    const Json* v = parent.object(key);
    if (!v) return;
    FieldReader r(*v, parent.pointerOf(key), parent.sink(), kMaterialSection);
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

// /anemone
const Field kAnSpecies{"species", FieldKind::Text, "the species' name, for people"};
const Field kAnPosition{"position", FieldKind::Vector, "the anemone's position (m)"};
const Field kAnPath{"path",
                    FieldKind::Other,
                    "placement: translate(path(t)) * matrix(t), after the response's own motion",
                    {},
                    {},
                    false,
                    "vector track (m)"};
const Field kAnMatrix{"matrix", FieldKind::Other, "placement: see path", {}, {},
                      false,    "matrix track"};
const Field kAnBody{"body", FieldKind::Object, "the column", {}, {}, false, "/anemone/body"};
const Field kAnPedal{"pedal_disc", FieldKind::Object,    "the foot", {}, {},
                     false,        "/anemone/pedal_disc"};
const Field kAnOral{"oral_disc", FieldKind::Object,   "the top disc", {}, {},
                    false,       "/anemone/oral_disc"};
const Field kAnDiscThickness{"disc_thickness", FieldKind::Length, "thickness of both discs"};
const Field kAnBlend{"body_blend_exponent", FieldKind::Number,
                     "Ricci's exponent joining the discs to the column (2; 1 is the plain sum)",
                     1.0, 16.0};
const Field kAnTentacles{"tentacles", FieldKind::Object,   "the tentacles", {}, {},
                         false,       "/anemone/tentacles"};
const Field kAnMaterials{"materials", FieldKind::Object,   "the parts' materials", {}, {},
                         false,       "/anemone/materials"};
const Section kAnemoneSection{
    "/anemone",
    "the sea anemone (\"preset\": a species file, overridden key by key)",
    {&kAnSpecies, &kAnPosition, &kAnPath, &kAnMatrix, &kAnBody, &kAnPedal, &kAnOral,
     &kAnDiscThickness, &kAnBlend, &kAnTentacles, &kAnMaterials}};

const Field kBodyLength{"length", FieldKind::Length, "column length"};
const Field kBodyRadius{"radius", FieldKind::Length, "column radius"};
const Section kBodySection{"/anemone/body", "the column", {&kBodyLength, &kBodyRadius}};

const Field kPedalRadius{"radius", FieldKind::Length, "pedal disc radius"};
const Section kPedalSection{"/anemone/pedal_disc", "the foot", {&kPedalRadius}};

const Field kOralRadius{"radius", FieldKind::Length, "oral disc radius"};
const Field kOralMouth{"mouth_radius", FieldKind::Length, "mouth radius"};
const Section kOralSection{"/anemone/oral_disc", "the top disc", {&kOralRadius, &kOralMouth}};

const Field kTePattern{"pattern", FieldKind::Integers, "tentacles per cycle, innermost first", 1,
                       1000};
const Field kTeDivergence{"divergence_degrees", FieldKind::Number,
                          "angle from one tentacle base to the next (137.5)", 0.0, 360.0};
const Field kTeBaseRadius{"base_radius",
                          FieldKind::Other,
                          "tentacle base radius: one, or one per cycle",
                          1e-9,
                          1.0,
                          false,
                          "length > 0 (m), or numbers in [1e-09, 1]"};
const Field kTeLength{"length", FieldKind::Length, "tentacle length"};
const Field kTeTipRadius{"tip_radius", FieldKind::Length, "tentacle tip radius"};
const Field kTeSeed{"seed", FieldKind::Integer, "random seed", 0.0, kMaxSeed};
const Field kTeNoise{"noise_frequency", FieldKind::Number,
                     "frequency of the tentacles' noise (Hz, 0.3)", 1e-6, 100.0};
const Field kTeLayers{"layers",
                      FieldKind::Object,
                      "the cycles' rest bends, innermost first (default: the paper's four)",
                      {},
                      {},
                      false,
                      "non-empty array of /anemone/tentacles/layers/N"};
const Section kTentaclesSection{"/anemone/tentacles",
                                "the tentacles",
                                {&kTePattern, &kTeDivergence, &kTeBaseRadius, &kTeLength,
                                 &kTeTipRadius, &kTeSeed, &kTeNoise, &kTeLayers}};

const Field kLaDirection{"direction",
                         FieldKind::Other,
                         "which way the layer's tentacles bend",
                         {},
                         {},
                         true,
                         "inward, outward, either or random"};
const Field kLaMin{"min_degrees",
                   FieldKind::Number,
                   "least rest bend; 0 <= min_degrees <= max_degrees <= 300",
                   {},
                   {},
                   true};
const Field kLaMax{"max_degrees", FieldKind::Number, "largest rest bend", {}, {}, true};
const Field kLaNoiseBend{"noise_bend_degrees", FieldKind::Number, "noise on the bend angle (deg)",
                         0.0, 90.0};
const Field kLaNoiseDirection{"noise_direction_degrees", FieldKind::Number,
                              "noise on the bend direction (deg)", 0.0, 180.0};
const Section kLayerSection{"/anemone/tentacles/layers/N",
                            "one layer of tentacles",
                            {&kLaDirection, &kLaMin, &kLaMax, &kLaNoiseBend, &kLaNoiseDirection}};

const Field kMaColumn{"column", FieldKind::Object, "the column's", {}, {}, false, "material"};
const Field kMaDiscs{"discs", FieldKind::Object, "the discs'", {}, {}, false, "material"};
const Field kMaTentacles{"tentacles", FieldKind::Object, "the tentacles'", {}, {},
                         false,       "material"};
const Section kMaterialsSection{
    "/anemone/materials", "the parts' materials", {&kMaColumn, &kMaDiscs, &kMaTentacles}};

// /starfish
const Field kStSpecies{"species", FieldKind::Text, "the species' name, for people"};
const Field kStArms{"arms", FieldKind::Integer, "number of arms", 1, 50};
const Field kStArmLength{"arm_length", FieldKind::Length, "arm length"};
const Field kStArmBase{"arm_base_radius", FieldKind::Length, "arm radius at the disc"};
const Field kStArmTip{"arm_tip_radius", FieldKind::Length, "arm radius at the tip"};
const Field kStDisc{"disc_radius", FieldKind::Length, "central disc radius"};
const Field kStThickness{"thickness", FieldKind::Length, "body thickness"};
const Field kStAngles{"arm_angles_degrees",
                      FieldKind::Other,
                      "each arm's angle about the disc",
                      -360.0,
                      720.0,
                      false,
                      "numbers in [-360, 720], or a scalar track read at each arm's index"};
const Field kStBumps{"bumps", FieldKind::Object, "the skin's bumps", {}, {},
                     false,   "/starfish/bumps"};
const Field kStMaterial{"material", FieldKind::Object, "the skin's material", {}, {},
                        false,      "material"};
const Field kStTexture{"texture",
                       FieldKind::Object,
                       "the skin's mottling",
                       {},
                       {},
                       false,
                       "/starfish/texture, or false for a plain skin"};
const Field kStPath{"path",
                    FieldKind::Other,
                    "the star's centre; the star turns to follow it, arm 0 leading",
                    {},
                    {},
                    true,
                    "vector track (m)"};
const Field kStHeading{"heading_degrees",
                       FieldKind::Other,
                       "the star's heading instead of following the path",
                       {},
                       {},
                       false,
                       "scalar track (deg)"};
const Field kStNoise{
    "arm_bend_noise",          FieldKind::Object, "each arm's noisy bending", {}, {}, false,
    "/starfish/arm_bend_noise"};
const Field kStReach{"reach", FieldKind::Object, "an arm reaching out", {}, {},
                     false,   "/starfish/reach"};
const Section kStarfishSection{"/starfish",
                               "the sea star (\"preset\": a species file, overridden key by key)",
                               {&kStSpecies, &kStArms, &kStArmLength, &kStArmBase, &kStArmTip,
                                &kStDisc, &kStThickness, &kStAngles, &kStBumps, &kStMaterial,
                                &kStTexture, &kStPath, &kStHeading, &kStNoise, &kStReach}};

const Field kBuPerArm{"per_arm", FieldKind::Integer, "bumps per arm", 0, 10000};
const Field kBuRadius{"radius", FieldKind::Length, "bump radius"};
const Field kBuSeed{"seed", FieldKind::Integer, "random seed", 0.0, kMaxSeed};
const Section kBumpsSection{
    "/starfish/bumps", "the skin's bumps", {&kBuPerArm, &kBuRadius, &kBuSeed}};

const Field kTxColor{"color", FieldKind::Numbers, "the mottles' linear RGB [r, g, b]", 0.0, 1.0};
const Field kTxSize{"size", FieldKind::Length, "mottle size"};
const Field kTxCoverage{"coverage", FieldKind::Number, "share of the skin mottled, in [0, 1]",
                        std::nullopt, 1.0};
const Field kTxSeed{"seed", FieldKind::Integer, "random seed", 0.0, kMaxSeed};
const Section kTextureSection{
    "/starfish/texture", "the skin's mottling", {&kTxColor, &kTxSize, &kTxCoverage, &kTxSeed}};

const Field kNoAmplitude{"amplitude_degrees", FieldKind::Number,
                         "bend amplitude (deg; below 0 is 0)", std::nullopt, 90.0};
const Field kNoFrequency{"frequency", FieldKind::Number, "bend frequency (1/s)", 0.0};
const Field kNoSeed{"seed", FieldKind::Integer, "random seed", 0.0, kMaxSeed};
const Field kNoArms{"arms", FieldKind::Integers,
                    "which arms bend with noise (default all), each < arms", 0.0, 49.0};
const Section kArmNoiseSection{"/starfish/arm_bend_noise",
                               "each arm's noisy bending",
                               {&kNoAmplitude, &kNoFrequency, &kNoSeed, &kNoArms}};

const Field kReArm{
    "arm", FieldKind::Integer, "the arm that lifts to touch the tentacles, < arms", 0.0, 49.0,
    true};
const Field kReDegrees{"degrees", FieldKind::Other,    "the reaching arm's bend", {}, {},
                       true,      "scalar track (deg)"};
const Section kReachSection{"/starfish/reach", "an arm reaching out", {&kReArm, &kReDegrees}};

/// A layer of /anemone/tentacles/layers: its direction and its range of angles.
TentacleLayer readTentacleLayer(const Json& v, const std::string& pointer, DiagnosticSink& sink) {
    FieldReader lr(v, pointer, sink, kLayerSection);
    TentacleLayer layer;
    if (auto dir = lr.string(kLaDirection)) {
        if (*dir == "inward")
            layer.direction = TentacleLayer::Direction::Inward;
        else if (*dir == "outward")
            layer.direction = TentacleLayer::Direction::Outward;
        else if (*dir == "either")
            layer.direction = TentacleLayer::Direction::Either;
        else if (*dir == "random")
            layer.direction = TentacleLayer::Direction::Random;
        else
            sink.error(lr.pointerOf(kLaDirection),
                       "expected \"inward\", \"outward\", \"either\" or "
                       "\"random\", got \"" +
                           *dir + "\"");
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
    FieldReader tr(t, pointer, sink, kTentaclesSection);
    if (auto pattern = tr.numbers(kTePattern)) {
        s.tentacles.pattern.clear();
        for (double n : *pattern) s.tentacles.pattern.push_back(int(n));
    }
    if (auto d = tr.number(kTeDivergence)) s.tentacles.divergenceDegrees = *d;
    if (tr.has(kTeBaseRadius)) {
        if (tr.get(kTeBaseRadius)->is_number()) {
            if (auto x = tr.json().number(kTeBaseRadius.name, false, 0.0))
                s.tentacles.baseRadius = {*x};
        } else if (auto radii = tr.numbers(kTeBaseRadius)) {
            s.tentacles.baseRadius = *radii;
        }
    }
    tr.length(kTeLength, s.tentacleLength);
    tr.length(kTeTipRadius, s.tentacleTipRadius);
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
        FieldReader br(*b, r.pointerOf(kAnBody), sink, kBodySection);
        br.length(kBodyLength, s.bodyLength);
        br.length(kBodyRadius, s.bodyRadius);
        br.finish();
    }
    if (const Json* d = r.object(kAnPedal)) {
        FieldReader dr(*d, r.pointerOf(kAnPedal), sink, kPedalSection);
        dr.length(kPedalRadius, s.pedalDiscRadius);
        dr.finish();
    }
    if (const Json* d = r.object(kAnOral)) {
        FieldReader dr(*d, r.pointerOf(kAnOral), sink, kOralSection);
        dr.length(kOralRadius, s.oralDiscRadius);
        dr.length(kOralMouth, s.mouthRadius);
        dr.finish();
    }
}

void readAnemone(const Json& v, TrackReader& tracks, DiagnosticSink& sink, CreatureScene& c) {
    const std::string p = "/anemone";
    FieldReader r(v, p, sink, kAnemoneSection);
    if (!v.is_object()) return;
    AnemoneSpecies s;
    s.layers = AnemoneSpecies::paperLayers();
    if (auto name = r.string(kAnSpecies)) c.anemoneSpecies = *name;
    if (auto pos = r.vec3(kAnPosition)) c.anemonePosition = *pos;
    if (const Json* path = r.get(kAnPath)) c.anemonePath = tracks.vec3(*path, r.pointerOf(kAnPath));
    if (const Json* m = r.get(kAnMatrix))
        c.anemoneMatrix = tracks.matrix(*m, r.pointerOf(kAnMatrix));
    readColumn(r, sink, s);
    r.length(kAnDiscThickness, s.discThickness);
    if (auto n = r.number(kAnBlend)) s.bodyBlendExponent = *n;
    if (const Json* t = r.object(kAnTentacles))
        readTentacles(*t, r.pointerOf(kAnTentacles), sink, s);
    if (const Json* m = r.object(kAnMaterials)) {
        FieldReader mr(*m, r.pointerOf(kAnMaterials), sink, kMaterialsSection);
        readMaterial(mr, kMaColumn, s.column);
        readMaterial(mr, kMaDiscs, s.discs);
        readMaterial(mr, kMaTentacles, s.tentacleMaterial);
        mr.finish();
    }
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
    FieldReader br(*b, r.pointerOf(kStBumps), sink, kBumpsSection);
    if (auto n = br.integer(kBuPerArm)) s.bumpsPerArm = int(*n);
    br.length(kBuRadius, s.bumpRadius);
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
    FieldReader tr(*t, r.pointerOf(kStTexture), sink, kTextureSection);
    if (auto c = tr.numbers(kTxColor)) {
        if (c->size() == 3)
            s.mottleColor = Vec3((*c)[0], (*c)[1], (*c)[2]);
        else
            sink.error(tr.pointerOf(kTxColor), "expected [r, g, b] in [0, 1]");
    }
    tr.length(kTxSize, s.mottleSize);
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
        FieldReader nr(*b, r.pointerOf(kStNoise), sink, kArmNoiseSection);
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
        FieldReader rr(*re, r.pointerOf(kStReach), sink, kReachSection);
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
    FieldReader r(v, p, sink, kStarfishSection);
    if (!v.is_object()) return;
    StarfishSpecies s;
    if (auto name = r.string(kStSpecies)) c.starfishSpecies = *name;
    if (auto n = r.integer(kStArms)) s.arms = int(*n);
    r.length(kStArmLength, s.armLength);
    r.length(kStArmBase, s.armBaseRadius);
    r.length(kStArmTip, s.armTipRadius);
    r.length(kStDisc, s.discRadius);
    r.length(kStThickness, s.thickness);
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

const std::pair<const char*, Phase> kPhaseNames[] = {{"initial_response", Phase::InitialResponse},
                                                     {"elongation", Phase::Elongation},
                                                     {"detachment", Phase::Detachment},
                                                     {"swimming", Phase::Swimming},
                                                     {"recovery", Phase::Recovery}};

// /response
const Field kReLatency{"latency", FieldKind::Number,
                       "seconds from a contact to the response, >= 0 (5)", std::nullopt, 3600.0};
const Field kReThreshold{"contact_threshold", FieldKind::Number,
                         "both fields reach it at a common point: the surfaces touch", 0.0, 1.0};
const Field kReStep{"contact_step", FieldKind::Number,
                    "seconds between contact tests (default: "
                    "one frame, at most 0.1)",
                    0.0, 10.0};
const Field kRePhases{"phases",
                      FieldKind::Object,
                      "the phases, in order (default: the paper's)",
                      {},
                      {},
                      false,
                      "array of at most 64 /response/phases/N"};
const Section kResponseSection{"/response",
                               "the anemone's escape response to the star",
                               {&kReLatency, &kReThreshold, &kReStep, &kRePhases}};

const Field kPhPhase{"phase",
                     FieldKind::Other,
                     "which phase",
                     {},
                     {},
                     true,
                     "initial_response, elongation, detachment, swimming or recovery"};
const Field kPhDuration{"duration", FieldKind::Number, "seconds", 0.0, 3600.0, true};
const Field kPhIntensity{"intensity", FieldKind::Number, "how strongly", 0.0, 10.0};
const Section kPhaseSection{"/response/phases/N",
                            "one phase (with the fields of its kind below)",
                            {&kPhPhase, &kPhDuration, &kPhIntensity}};

const Field kElVolume{"volume_gain", FieldKind::Number, "relative volume gained", -0.9, 2.0};
const Field kElStretch{"stretch", FieldKind::Number, "column stretch factor", 0.2, 5.0};
const Field kElGrowth{"tentacle_growth", FieldKind::Number, "tentacle length factor", 0.1, 5.0};
const Section kElongationSection{"/response/phases/N (elongation)",
                                 "the column stretches",
                                 {&kElVolume, &kElStretch, &kElGrowth}};

const Field kDePedal{"pedal_shrink", FieldKind::Number, "pedal disc scale", 0.2, 1.0};
const Field kDeDome{"dome_height", FieldKind::Number, "height of the pedal disc's dome (m)", 0.0,
                    1.0};
const Field kDeJerk{"jerk_height", FieldKind::Number, "height of the upward jerk (m)", std::nullopt,
                    10.0};
const Field kDeSpins{"spins", FieldKind::Number, "turns about the axis while detaching",
                     std::nullopt, 100.0};
const Section kDetachmentSection{"/response/phases/N (detachment)",
                                 "the foot lets go",
                                 {&kDePedal, &kDeDome, &kDeJerk, &kDeSpins}};

const Field kSwFlexions{"flexions", FieldKind::Integer, "swimming flexions", 0, 1000};
const Field kSwBend{"bend_degrees", FieldKind::Number, "bend of each flexion", std::nullopt, 180.0};
const Field kSwWhirlTurns{"whirl_turns", FieldKind::Number, "turns of the whirl", 0.0, 100.0};
const Field kSwWhirlSeconds{"whirl_seconds", FieldKind::Number, "seconds of the whirl", 0.0,
                            3600.0};
const Field kSwFast{"fast_fraction", FieldKind::Number, "share of a flexion that is fast", 0.01,
                    0.99};
const Field kSwVigour{"vigour_stretch", FieldKind::Number, "stretch with vigour", 0.0, 5.0};
const Field kSwDrift{"drift", FieldKind::Vector, "drift over the phase (m)"};
const Section kSwimmingSection{
    "/response/phases/N (swimming)",
    "the body flexes and swims",
    {&kSwFlexions, &kSwBend, &kSwWhirlTurns, &kSwWhirlSeconds, &kSwFast, &kSwVigour, &kSwDrift}};

const Field kRcFall{"fall_degrees", FieldKind::Number, "tilt of the fall", std::nullopt, 180.0};
const Field kRcFallSeconds{"fall_seconds", FieldKind::Number, "seconds of the fall", 0.0, 3600.0};
const Field kRcInert{"inert_seconds", FieldKind::Number, "seconds lying inert", 0.0, 3600.0};
const Section kRecoverySection{"/response/phases/N (recovery)",
                               "the anemone falls and rests",
                               {&kRcFall, &kRcFallSeconds, &kRcInert}};

ResponseSettings readResponse(const Json* v, DiagnosticSink& sink, double& threshold,
                              double& step) {
    ResponseSettings out;
    out.phases = ResponseSettings::paperPhases();
    if (!v) return out;
    FieldReader r(*v, "/response", sink, kResponseSection);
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
                FieldReader fr((*phases)[i], pp + "/" + std::to_string(i), sink, kPhaseSection);
                PhaseSettings ph;
                if (auto name = fr.string(kPhPhase)) {
                    bool known = false;
                    for (const auto& [n, phase] : kPhaseNames)
                        if (*name == n) ph.phase = phase, known = true;
                    if (!known)
                        sink.error(fr.pointerOf(kPhPhase),
                                   "expected one of initial_response, elongation, "
                                   "detachment, swimming, recovery, got \"" +
                                       *name + "\"");
                }
                if (auto d = fr.number(kPhDuration)) ph.duration = *d;
                if (auto x = fr.number(kPhIntensity)) ph.intensity = *x;
                switch (ph.phase) {
                    case Phase::Elongation:
                        fr.also(kElongationSection);
                        if (auto x = fr.number(kElVolume)) ph.volumeGain = *x;
                        if (auto x = fr.number(kElStretch)) ph.stretch = *x;
                        if (auto x = fr.number(kElGrowth)) ph.tentacleGrowth = *x;
                        break;
                    case Phase::Detachment:
                        fr.also(kDetachmentSection);
                        if (auto x = fr.number(kDePedal)) ph.pedalShrink = *x;
                        if (auto x = fr.number(kDeDome)) ph.domeHeight = *x;
                        if (auto x = fr.number(kDeJerk)) ph.jerkHeight = *x;
                        if (auto x = fr.number(kDeSpins)) ph.spins = *x;
                        break;
                    case Phase::Swimming:
                        fr.also(kSwimmingSection);
                        if (auto x = fr.integer(kSwFlexions)) ph.flexions = int(*x);
                        if (auto x = fr.number(kSwBend)) ph.bendDegrees = *x;
                        if (auto x = fr.number(kSwWhirlTurns)) ph.whirlTurns = *x;
                        if (auto x = fr.number(kSwWhirlSeconds)) ph.whirlSeconds = *x;
                        if (auto x = fr.number(kSwFast)) ph.fastFraction = *x;
                        if (auto x = fr.number(kSwVigour)) ph.vigourStretch = *x;
                        if (auto x = fr.vec3(kSwDrift)) ph.drift = *x;
                        break;
                    case Phase::Recovery:
                        fr.also(kRecoverySection);
                        if (auto x = fr.number(kRcFall)) ph.fallDegrees = *x;
                        if (auto x = fr.number(kRcFallSeconds)) ph.fallSeconds = *x;
                        if (auto x = fr.number(kRcInert)) ph.inertSeconds = *x;
                        break;
                    default:
                        break;
                }
                fr.finish();
                out.phases.push_back(ph);
            }
        }
    }
    r.finish();
    return out;
}

/// Every section, in reading order, for the listing.
const Section* const kCreatureSections[] = {
    &kAnemoneSection,    &kBodySection,     &kPedalSection,     &kOralSection,
    &kTentaclesSection,  &kLayerSection,    &kMaterialsSection, &kMaterialSection,
    &kStarfishSection,   &kBumpsSection,    &kTextureSection,   &kArmNoiseSection,
    &kReachSection,      &kResponseSection, &kPhaseSection,     &kElongationSection,
    &kDetachmentSection, &kSwimmingSection, &kRecoverySection};

std::string describeField(const Field& f) {
    char buf[160];
    const auto g = [](double x) {
        char b[32];
        std::snprintf(b, sizeof b, "%g", x);
        return std::string(b);
    };
    const auto whole = [](double x) {
        char b[32];
        std::snprintf(b, sizeof b, "%.0f", x);
        return std::string(b);
    };
    std::string t;
    switch (f.kind) {
        case FieldKind::Length:
            t = "length > 0 (m)";
            break;
        case FieldKind::Number:
            t = "number";
            if (f.lo) t += " > " + g(*f.lo);
            if (f.hi) t += std::string(f.lo ? "," : "") + " <= " + g(*f.hi);
            break;
        case FieldKind::Integer:
            t = "integer in [" + whole(*f.lo) + ", " + whole(*f.hi) + "]";
            break;
        case FieldKind::Text:
            t = "string";
            break;
        case FieldKind::Vector:
            t = "[x, y, z]";
            break;
        case FieldKind::Numbers:
            t = "numbers in [" + g(*f.lo) + ", " + g(*f.hi) + "]";
            break;
        case FieldKind::Integers:
            t = "integers in [" + whole(*f.lo) + ", " + whole(*f.hi) + "]";
            break;
        case FieldKind::Object:
        case FieldKind::Other:
            t = f.takes;
            break;
    }
    std::snprintf(buf, sizeof buf, "%s", f.required ? "required" : "optional");
    return t + "; " + buf;
}

}  // namespace

std::vector<CreatureSectionDoc> creatureSections() {
    std::vector<CreatureSectionDoc> out;
    for (const Section* s : kCreatureSections) {
        CreatureSectionDoc d{s->pointer, s->doc, {}};
        for (const Field* f : s->fields) d.fields.push_back({f->name, describeField(*f), f->doc});
        out.push_back(std::move(d));
    }
    return out;
}

StarfishPose CreatureScene::starfishPose(double t) const {
    StarfishPose pose;
    Mat4 m = starfishOrientation ? starfishOrientation->at(t) : Mat4(1.0);
    m[3] = glm::dvec4(starfishPath->at(t), 1.0);
    pose.placement = m;
    for (const ScalarTrack& b : armBends) pose.armBendDegrees.push_back(b->at(t));
    return pose;
}

Mat4 CreatureScene::anemonePlacement(double t) const {
    Mat4 m = anemoneMatrix ? anemoneMatrix->at(t) : Mat4(1.0);
    if (anemonePath) m = glm::translate(Mat4(1.0), anemonePath->at(t)) * m;
    return m;
}

AnemonePose CreatureScene::anemonePose(double t) const {
    AnemonePose pose = response ? response->poseAt(t) : anemone->restPose(anemonePosition);
    pose.timeSeconds = t;
    pose.placement = anemonePlacement(t);
    if (adhesions.empty() || !starfish) return pose;
    // Held tentacles: the tip on its point of the star, let go over kReleaseSeconds.
    std::optional<StarfishPose> star;
    for (const Adhesion& a : adhesions) {
        if (t < a.from || t >= a.until + kReleaseSeconds) continue;
        if (!star) star = starfishPose(t);
        const double x = std::clamp((t - a.until) / kReleaseSeconds, 0.0, 1.0);
        const size_t n = anemone->bases().size();
        pose.holdWeight.resize(n, 0.0);
        pose.holdTarget.resize(n, Vec3(0.0));
        pose.holdWeight[size_t(a.tentacle)] = 1.0 - x * x * (3.0 - 2.0 * x);
        pose.holdTarget[size_t(a.tentacle)] = starfish->pointOf(*star, a.anchor);
    }
    return pose;
}

NodePtr CreatureScene::pose(double t) const {
    if (!anemone) return starfish->model(starfishPose(t)).node;
    const AnemoneModel a = anemone->model(anemonePose(t));
    if (!starfish) return a.node;
    // body - tentacles - star, a path: each tentacle blends with the body and with the star and
    // never with another tentacle (their union), and the body never with the star.
    const NodePtr star = starfish->model(starfishPose(t)).node;
    if (a.tentacles.empty())  // all retracted: the body and the star meet without blending
        return std::make_shared<ControlledBlend>(std::vector<NodePtr>{a.body, star},
                                                 std::vector<BlendLink>{});
    const std::vector<NodePtr> parts{a.body, std::make_shared<Union>(a.tentacles), star};
    return std::make_shared<ControlledBlend>(parts, std::vector<BlendLink>{{0, 1}, {1, 2}});
}

std::vector<size_t> CreatureScene::touchedTentacles(double t, const AnemoneModel& a,
                                                    size_t samples) const {
    std::vector<size_t> out;
    if (!starfish) return out;
    const StarfishModel s = starfish->model(starfishPose(t), false);
    const Box3 starBox = s.node->bounds();
    for (size_t i = 0; i < a.tentacles.size(); ++i) {
        const Box3 b = a.tentacles[i]->bounds().intersection(starBox);
        if (b.empty()) continue;
        const Vec3 size = b.size();
        const double h = std::max(anemone->species().tentacleTipRadius,
                                  std::max({size.x, size.y, size.z}) / double(samples));
        bool touched = false;
        for (double x = b.lo.x; x <= b.hi.x && !touched; x += h)
            for (double y = b.lo.y; y <= b.hi.y && !touched; y += h)
                for (double z = b.lo.z; z <= b.hi.z && !touched; z += h) {
                    const Vec3 q(x, y, z);
                    touched = a.tentacles[i]->value(q) >= contactThreshold &&
                              s.upperField(q) >= contactThreshold;
                }
        if (touched) out.push_back(i);
    }
    return out;
}

void CreatureScene::findAdhesions(double step) {
    adhesions.clear();
    if (!anemone || !starfish || !response) return;
    for (const Episode& e : response->episodes()) {
        double until = e.start;  // the initial response draws the tentacles in
        for (size_t i = 0; i < response->settings().phases.size(); ++i)
            if (response->settings().phases[i].phase == Phase::InitialResponse) {
                until = e.phaseStarts[i];
                break;
            }
        std::vector<bool> held(anemone->bases().size(), false);
        for (double t = e.contact; t < until; t += step) {
            const AnemoneModel a = anemone->model(anemonePose(t));
            const StarfishPose star = starfishPose(t);
            for (size_t k : touchedTentacles(t, a, 8)) {
                const int index = a.tentacleIndex[k];
                if (held[size_t(index)]) continue;
                held[size_t(index)] = true;
                adhesions.push_back({index, t, until, starfish->anchorOf(star, a.tentacleTips[k])});
            }
        }
    }
}

bool CreatureScene::touching(double t, const AnemonePose& unplaced) const {
    AnemonePose pose = unplaced;  // the response's pose, placed by the scene's tracks
    pose.placement = anemonePlacement(t);
    if (!anemone || !starfish) return false;
    // Far apart, nothing can touch: the star's reach against the anemone's largest extent.
    const AnemoneSpecies& sp = anemone->species();
    const double anemoneReach = sp.bodyLength * 3.0 + sp.tentacleLength * 3.0 + sp.oralDiscRadius;
    const Vec3 placed(pose.placement * glm::dvec4(pose.position, 1.0));
    if (glm::length(starfishPath->at(t) - placed) > starfish->reach() + anemoneReach) return false;
    const AnemoneModel a = anemone->model(pose);
    const StarfishModel s = starfish->model(starfishPose(t), false);
    const Box3 starBox = s.node->bounds();
    for (const NodePtr& tentacle : a.tentacles) {
        const Box3 b = tentacle->bounds().intersection(starBox);
        if (b.empty()) continue;
        // Sample the overlap of the supports finely enough to see a tip touch.
        const Vec3 size = b.size();
        const double h = std::max(anemone->species().tentacleTipRadius,
                                  std::max({size.x, size.y, size.z}) / 16.0);
        for (double x = b.lo.x; x <= b.hi.x; x += h)
            for (double y = b.lo.y; y <= b.hi.y; y += h)
                for (double z = b.lo.z; z <= b.hi.z; z += h) {
                    const Vec3 q(x, y, z);
                    if (tentacle->value(q) >= contactThreshold &&
                        s.upperField(q) >= contactThreshold)
                        return true;
                }
    }
    return false;
}

CreatureState CreatureScene::state(double t) const {
    CreatureState out;
    out.timeSeconds = t;
    out.phase = phaseName(response ? response->phaseAt(t) : Phase::Rest);
    if (!anemone) return out;
    const AnemonePose pose = anemonePose(t);
    const AnemoneModel a = anemone->model(pose);
    for (const Vec3& tip : a.tentacleTips)
        if (a.body->value(tip) < 0.5) ++out.tentaclesVisible;
    out.pedalDiscDiameter = a.pedalDiscDiameter;
    out.bodyAxis = a.axis;
    out.oralDiscDiameter = a.oralDiscDiameter;
    out.columnRadius = a.columnRadius;
    for (double w : pose.holdWeight) out.tentaclesAdhered += w >= 0.5 ? 1 : 0;
    out.flexions = response ? response->flexionsBy(t) : 0;
    out.activity = activityName(response ? response->activityAt(t) : Activity::Attached);
    // The tips' mean speed, by a backward difference over kTipSpeedStep, tentacle by tentacle.
    const AnemoneModel before = anemone->model(anemonePose(t - kTipSpeedStep));
    double sum = 0.0;
    int count = 0;
    for (size_t i = 0, j = 0; i < a.tentacleTips.size(); ++i) {
        while (j < before.tentacleIndex.size() && before.tentacleIndex[j] < a.tentacleIndex[i]) ++j;
        if (j == before.tentacleIndex.size() || before.tentacleIndex[j] != a.tentacleIndex[i])
            continue;
        sum += glm::length(a.tentacleTips[i] - before.tentacleTips[j]) / kTipSpeedStep;
        ++count;
    }
    out.tentacleTipSpeed = count > 0 ? sum / count : 0.0;
    return out;
}

std::shared_ptr<CreatureScene> readCreatures(const Json& root, const std::string& sceneFile,
                                             TrackReader& tracks, DiagnosticSink& sink, double t0,
                                             double t1, double fps) {
    auto c = std::make_shared<CreatureScene>();
    const bool hadErrors = !sink.empty();
    if (root.contains("anemone"))
        readAnemone(withPreset(root["anemone"], "/anemone", sceneFile, sink), tracks, sink, *c);
    if (root.contains("starfish"))
        readStarfish(withPreset(root["starfish"], "/starfish", sceneFile, sink), tracks, sink, *c);
    double step = std::min(0.1, 1.0 / fps);  // bisection then finds the contact to step / 64
    const Json* response = root.contains("response") ? &root["response"] : nullptr;
    ResponseSettings settings = readResponse(response, sink, c->contactThreshold, step);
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
            c->response =
                std::make_unique<EscapeResponse>(*c->anemone, settings, c->anemonePosition);
            const CreatureScene& scene = *c;
            c->response->simulate(
                [&scene](double t, const AnemonePose& p) { return scene.touching(t, p); }, t0, t1,
                step);
            c->findAdhesions(std::max(step, 0.1));
        } catch (const ValueError& e) {
            sink.error(response ? "/response" : "/anemone", e.what());
            return nullptr;
        }
    }
    return c;
}

}  // namespace blobflow
