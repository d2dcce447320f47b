#include "pipeline/config/creature_scene.h"

#include "core/atomic_file.h"
#include "core/config_error.h"
#include "core/io_error.h"
#include "core/value_error.h"
#include "nodes/blends.h"
#include "nodes/noise_track.h"
#include "pipeline/config/load_limits.h"
#include "pipeline/config/track_reader.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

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
        sink.error(pointer + "/preset", "expected the path of a preset file, got " + describeJsonType(name));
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

std::optional<Vec3> readVec3(JsonObjectReader& r, const std::string& key) {
    const Json* v = r.get(key);
    if (!v) return std::nullopt;
    if (!v->is_array() || v->size() != 3 || !(*v)[0].is_number() || !(*v)[1].is_number() ||
        !(*v)[2].is_number()) {
        r.sink().error(r.pointerOf(key), "expected [x, y, z], got " + describeJsonType(*v));
        return std::nullopt;
    }
    return Vec3((*v)[0].get<double>(), (*v)[1].get<double>(), (*v)[2].get<double>());
}

/// An array of numbers each within [lo, hi]; integers only when `integers`.
std::optional<std::vector<double>> readNumbers(JsonObjectReader& r, const std::string& key,
                                               double lo, double hi, bool integers) {
    const Json* v = r.get(key);
    if (!v) return std::nullopt;
    char range[96];
    std::snprintf(range, sizeof range, " in [%g, %g]", lo, hi);
    const std::string what = std::string(integers ? "integers" : "numbers") + range;
    if (!v->is_array() || v->empty()) {
        r.sink().error(r.pointerOf(key), "expected a non-empty array of " + what + ", got " +
                                             describeJsonType(*v));
        return std::nullopt;
    }
    std::vector<double> out;
    for (size_t i = 0; i < v->size(); ++i) {
        const Json& x = (*v)[i];
        const bool ok = (integers ? x.is_number_integer() : x.is_number()) &&
                        x.get<double>() >= lo && x.get<double>() <= hi;
        if (!ok) {
            r.sink().error(r.pointerOf(key) + "/" + std::to_string(i),
                           "expected one of " + what + ", got " + describeJsonType(x));
            return std::nullopt;
        }
        out.push_back(x.get<double>());
    }
    return out;
}

void readMaterial(JsonObjectReader& parent, const std::string& key, Material& m) {
    const Json* v = parent.object(key, false);
    if (!v) return;
    JsonObjectReader r(*v, parent.pointerOf(key), parent.sink());
    if (auto c = readNumbers(r, "color", 0.0, 1.0, false)) {
        if (c->size() == 3) m.baseColor = Vec3((*c)[0], (*c)[1], (*c)[2]);
        else r.sink().error(r.pointerOf("color"), "expected [r, g, b] in [0, 1]");
    }
    if (auto x = r.number("roughness", false, std::nullopt, 1.0)) {
        if (*x >= 0.0) m.roughness = *x;
        else r.sink().error(r.pointerOf("roughness"), "expected a number in [0, 1]");
    }
    r.finish();
}

/// A positive length (metres) into `out` if present.
void length(JsonObjectReader& r, const std::string& key, double& out) {
    if (auto x = r.number(key, false, 0.0)) out = *x;
}

void readAnemone(const Json& v, TrackReader& tracks, DiagnosticSink& sink, CreatureScene& c) {
    const std::string p = "/anemone";
    JsonObjectReader r(v, p, sink);
    if (!v.is_object()) return;
    AnemoneSpecies s;
    s.layers = AnemoneSpecies::paperLayers();
    if (auto name = r.string("species", false)) c.anemoneSpecies = *name;
    if (auto pos = readVec3(r, "position")) c.anemonePosition = *pos;
    if (const Json* path = r.get("path")) c.anemonePath = tracks.vec3(*path, r.pointerOf("path"));
    if (const Json* m = r.get("matrix")) c.anemoneMatrix = tracks.matrix(*m, r.pointerOf("matrix"));
    if (const Json* b = r.object("body", false)) {
        JsonObjectReader br(*b, r.pointerOf("body"), sink);
        length(br, "length", s.bodyLength);
        length(br, "radius", s.bodyRadius);
        br.finish();
    }
    if (const Json* d = r.object("pedal_disc", false)) {
        JsonObjectReader dr(*d, r.pointerOf("pedal_disc"), sink);
        length(dr, "radius", s.pedalDiscRadius);
        dr.finish();
    }
    if (const Json* d = r.object("oral_disc", false)) {
        JsonObjectReader dr(*d, r.pointerOf("oral_disc"), sink);
        length(dr, "radius", s.oralDiscRadius);
        length(dr, "mouth_radius", s.mouthRadius);
        dr.finish();
    }
    length(r, "disc_thickness", s.discThickness);
    if (auto n = r.number("body_blend_exponent", false, 1.0, 16.0)) s.bodyBlendExponent = *n;
    if (const Json* t = r.object("tentacles", false)) {
        JsonObjectReader tr(*t, r.pointerOf("tentacles"), sink);
        if (auto pattern = readNumbers(tr, "pattern", 1, 1000, true)) {
            s.tentacles.pattern.clear();
            for (double n : *pattern) s.tentacles.pattern.push_back(int(n));
        }
        if (auto d = tr.number("divergence_degrees", false, 0.0, 360.0)) s.tentacles.divergenceDegrees = *d;
        if (tr.has("base_radius")) {
            if (tr.get("base_radius")->is_number()) {
                if (auto x = tr.number("base_radius", false, 0.0)) s.tentacles.baseRadius = {*x};
            } else if (auto radii = readNumbers(tr, "base_radius", 1e-9, 1.0, false)) {
                s.tentacles.baseRadius = *radii;
            }
        }
        length(tr, "length", s.tentacleLength);
        length(tr, "tip_radius", s.tentacleTipRadius);
        if (auto seed = tr.integer("seed", false, 0, 1LL << 53)) s.seed = uint64_t(*seed);
        if (auto f = tr.number("noise_frequency", false, 1e-6, 100.0)) s.noiseFrequency = *f;
        if (const Json* layers = tr.get("layers")) {
            const std::string lp = tr.pointerOf("layers");
            if (!layers->is_array() || layers->empty()) {
                sink.error(lp, "expected a non-empty array of layers, got " + describeJsonType(*layers));
            } else {
                s.layers.clear();
                for (size_t i = 0; i < layers->size(); ++i) {
                    JsonObjectReader lr((*layers)[i], lp + "/" + std::to_string(i), sink);
                    TentacleLayer layer;
                    if (auto dir = lr.string("direction", true)) {
                        if (*dir == "inward") layer.direction = TentacleLayer::Direction::Inward;
                        else if (*dir == "outward") layer.direction = TentacleLayer::Direction::Outward;
                        else if (*dir == "either") layer.direction = TentacleLayer::Direction::Either;
                        else if (*dir == "random") layer.direction = TentacleLayer::Direction::Random;
                        else sink.error(lr.pointerOf("direction"),
                                        "expected \"inward\", \"outward\", \"either\" or \"random\", got \"" + *dir + "\"");
                    }
                    if (auto lo = lr.number("min_degrees", true)) layer.minDegrees = *lo;
                    if (auto hi = lr.number("max_degrees", true)) layer.maxDegrees = *hi;
                    if (auto x = lr.number("noise_bend_degrees", false, 0.0, 90.0)) layer.noiseBendDegrees = *x;
                    if (auto x = lr.number("noise_direction_degrees", false, 0.0, 180.0))
                        layer.noiseDirectionDegrees = *x;
                    if (!(layer.minDegrees >= 0.0 && layer.minDegrees <= layer.maxDegrees &&
                          layer.maxDegrees <= 300.0))
                        sink.error(lr.pointer(), "expected 0 <= min_degrees <= max_degrees <= 300");
                    lr.finish();
                    s.layers.push_back(layer);
                }
            }
        }
        tr.finish();
    }
    if (const Json* m = r.object("materials", false)) {
        JsonObjectReader mr(*m, r.pointerOf("materials"), sink);
        readMaterial(mr, "column", s.column);
        readMaterial(mr, "discs", s.discs);
        readMaterial(mr, "tentacles", s.tentacleMaterial);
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

void readStarfish(const Json& v, TrackReader& tracks, DiagnosticSink& sink, CreatureScene& c) {
    const std::string p = "/starfish";
    JsonObjectReader r(v, p, sink);
    if (!v.is_object()) return;
    StarfishSpecies s;
    if (auto name = r.string("species", false)) c.starfishSpecies = *name;
    if (auto n = r.integer("arms", false, 1, 50)) s.arms = int(*n);
    length(r, "arm_length", s.armLength);
    length(r, "arm_base_radius", s.armBaseRadius);
    length(r, "arm_tip_radius", s.armTipRadius);
    length(r, "disc_radius", s.discRadius);
    length(r, "thickness", s.thickness);
    // The arms' angles: an array, or a scalar track (the paper's data track) read at each arm's
    // index, 0 to arms - 1.
    ScalarTrack armAngles;
    if (const Json* a = r.get("arm_angles_degrees"); a && a->is_object()) {
        armAngles = tracks.scalar(*a, r.pointerOf("arm_angles_degrees"));
    } else if (auto angles = readNumbers(r, "arm_angles_degrees", -360.0, 720.0, false)) {
        s.armAnglesDegrees = *angles;
    }
    if (const Json* b = r.object("bumps", false)) {
        JsonObjectReader br(*b, r.pointerOf("bumps"), sink);
        if (auto n = br.integer("per_arm", false, 0, 10000)) s.bumpsPerArm = int(*n);
        length(br, "radius", s.bumpRadius);
        if (auto seed = br.integer("seed", false, 0, 1LL << 53)) s.seed = uint64_t(*seed);
        br.finish();
    }
    readMaterial(r, "material", s.skin);
    if (const Json* tx = r.get("texture")) {
        // The skin's mottling: an object, or false for a plain skin.
        if (tx->is_boolean() && !tx->get<bool>()) {
            s.mottled = false;
        } else if (const Json* t = r.object("texture", false)) {
            JsonObjectReader tr(*t, r.pointerOf("texture"), sink);
            if (auto c = readNumbers(tr, "color", 0.0, 1.0, false)) {
                if (c->size() == 3) s.mottleColor = Vec3((*c)[0], (*c)[1], (*c)[2]);
                else sink.error(tr.pointerOf("color"), "expected [r, g, b] in [0, 1]");
            }
            length(tr, "size", s.mottleSize);
            if (auto x = tr.number("coverage", false, std::nullopt, 1.0)) {
                if (*x >= 0.0) s.mottleCoverage = *x;
                else sink.error(tr.pointerOf("coverage"), "expected a number in [0, 1]");
            }
            if (auto seed = tr.integer("seed", false, 0, 1LL << 53)) s.mottleSeed = uint64_t(*seed);
            tr.finish();
        }
    }
    if (const Json* path = r.get("path")) c.starfishPath = tracks.vec3(*path, r.pointerOf("path"));
    else sink.error(r.pointerOf("path"), "required: the star's path (a vector track)");
    if (const Json* h = r.get("heading_degrees")) {
        if (ScalarTrack heading = tracks.scalar(*h, r.pointerOf("heading_degrees")))
            c.starfishOrientation = std::make_shared<RotateTrack>(
                std::make_shared<ConstantTrack<Vec3>>(Vec3(0, 1, 0)), heading);
    } else if (c.starfishPath) {
        c.starfishOrientation = std::make_shared<FollowPathTrack>(c.starfishPath, Vec3(0, 1, 0), 0);
    }
    // Each arm bends a little with its own noise; the reaching arm adds its track.
    std::vector<int> bentArms;  // the arms the noise bends; all by default
    for (int i = 0; i < s.arms; ++i) bentArms.push_back(i);
    NoiseSettings noise;
    noise.amplitude = 4.0;
    noise.frequency = 0.3;
    noise.seed = 11;
    if (const Json* b = r.object("arm_bend_noise", false)) {
        JsonObjectReader nr(*b, r.pointerOf("arm_bend_noise"), sink);
        if (auto a = nr.number("amplitude_degrees", false, std::nullopt, 90.0)) noise.amplitude = std::max(0.0, *a);
        if (auto f = nr.number("frequency", false, 0.0)) noise.frequency = *f;
        if (auto seed = nr.integer("seed", false, 0, 1LL << 53)) noise.seed = uint64_t(*seed);
        if (auto arms = readNumbers(nr, "arms", 0, s.arms - 1, true)) {
            bentArms.clear();
            for (double a : *arms) bentArms.push_back(int(a));
        }
        nr.finish();
    }
    int reachArm = -1;
    ScalarTrack reach;
    if (const Json* re = r.object("reach", false)) {
        JsonObjectReader rr(*re, r.pointerOf("reach"), sink);
        if (auto arm = rr.integer("arm", true, 0, s.arms - 1)) reachArm = int(*arm);
        if (const Json* d = rr.get("degrees")) reach = tracks.scalar(*d, rr.pointerOf("degrees"));
        else sink.error(rr.pointerOf("degrees"), "required: the reaching arm's bend (a scalar track)");
        rr.finish();
    }
    r.finish();
    if (!sink.empty()) return;
    if (armAngles)
        for (int i = 0; i < s.arms; ++i) s.armAnglesDegrees.push_back(armAngles->at(double(i)));
    for (int i = 0; i < s.arms; ++i) {
        NoiseSettings armNoise = noise;
        armNoise.seed = noise.seed * 31 + uint64_t(i);
        if (std::find(bentArms.begin(), bentArms.end(), i) == bentArms.end()) armNoise.amplitude = 0.0;
        ScalarTrack bend = std::make_shared<NoiseTrack<double>>(armNoise, 0.0);
        if (i == reachArm && reach) bend = std::make_shared<CombineTrack<double, double, double>>(CombineOp::Add, bend, reach);
        c.armBends.push_back(bend);
    }
    try {
        c.starfish.emplace(s);
    } catch (const ValueError& e) {
        sink.error(p, e.what());
    }
}

const std::pair<const char*, Phase> kPhaseNames[] = {
    {"initial_response", Phase::InitialResponse}, {"elongation", Phase::Elongation},
    {"detachment", Phase::Detachment},             {"swimming", Phase::Swimming},
    {"recovery", Phase::Recovery}};

ResponseSettings readResponse(const Json* v, DiagnosticSink& sink, double& threshold, double& step) {
    ResponseSettings out;
    out.phases = ResponseSettings::paperPhases();
    if (!v) return out;
    JsonObjectReader r(*v, "/response", sink);
    if (auto l = r.number("latency", false, std::nullopt, 3600.0)) {
        if (*l >= 0.0) out.latency = *l;
        else sink.error("/response/latency", "expected seconds >= 0");
    }
    if (auto t = r.number("contact_threshold", false, 0.0, 1.0)) threshold = *t;
    if (auto s = r.number("contact_step", false, 0.0, 10.0)) step = *s;
    if (const Json* phases = r.get("phases")) {
        const std::string pp = "/response/phases";
        if (!phases->is_array()) {
            sink.error(pp, "expected an array of phases, got " + describeJsonType(*phases));
        } else {
            out.phases.clear();
            if (phases->size() > 64)  // each frame's pose walks them
                sink.error(pp, "expected at most 64 phases, got " + std::to_string(phases->size()));
            for (size_t i = 0; i < phases->size() && i < 64; ++i) {
                JsonObjectReader fr((*phases)[i], pp + "/" + std::to_string(i), sink);
                PhaseSettings ph;
                if (auto name = fr.string("phase", true)) {
                    bool known = false;
                    for (const auto& [n, phase] : kPhaseNames)
                        if (*name == n) ph.phase = phase, known = true;
                    if (!known)
                        sink.error(fr.pointerOf("phase"), "expected one of initial_response, elongation, "
                                                          "detachment, swimming, recovery, got \"" + *name + "\"");
                }
                if (auto d = fr.number("duration", true, 0.0, 3600.0)) ph.duration = *d;
                if (auto x = fr.number("intensity", false, 0.0, 10.0)) ph.intensity = *x;
                switch (ph.phase) {
                    case Phase::Elongation:
                        if (auto x = fr.number("volume_gain", false, -0.9, 2.0)) ph.volumeGain = *x;
                        if (auto x = fr.number("stretch", false, 0.2, 5.0)) ph.stretch = *x;
                        if (auto x = fr.number("tentacle_growth", false, 0.1, 5.0)) ph.tentacleGrowth = *x;
                        break;
                    case Phase::Detachment:
                        if (auto x = fr.number("pedal_shrink", false, 0.2, 1.0)) ph.pedalShrink = *x;
                        if (auto x = fr.number("dome_height", false, 0.0, 1.0)) ph.domeHeight = *x;
                        if (auto x = fr.number("jerk_height", false, std::nullopt, 10.0)) ph.jerkHeight = *x;
                        if (auto x = fr.number("spins", false, std::nullopt, 100.0)) ph.spins = *x;
                        break;
                    case Phase::Swimming:
                        if (auto x = fr.integer("flexions", false, 0, 1000)) ph.flexions = int(*x);
                        if (auto x = fr.number("bend_degrees", false, std::nullopt, 180.0)) ph.bendDegrees = *x;
                        if (auto x = fr.number("whirl_turns", false, 0.0, 100.0)) ph.whirlTurns = *x;
                        if (auto x = fr.number("whirl_seconds", false, 0.0, 3600.0)) ph.whirlSeconds = *x;
                        if (auto x = fr.number("fast_fraction", false, 0.01, 0.99)) ph.fastFraction = *x;
                        if (auto x = fr.number("vigour_stretch", false, 0.0, 5.0)) ph.vigourStretch = *x;
                        if (auto x = readVec3(fr, "drift")) ph.drift = *x;
                        break;
                    case Phase::Recovery:
                        if (auto x = fr.number("fall_degrees", false, std::nullopt, 180.0)) ph.fallDegrees = *x;
                        if (auto x = fr.number("fall_seconds", false, 0.0, 3600.0)) ph.fallSeconds = *x;
                        if (auto x = fr.number("inert_seconds", false, 0.0, 3600.0)) ph.inertSeconds = *x;
                        break;
                    default: break;
                }
                fr.finish();
                out.phases.push_back(ph);
            }
        }
    }
    r.finish();
    return out;
}

}  // namespace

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

std::vector<size_t> CreatureScene::touchedTentacles(double t, const AnemoneModel& a, size_t samples) const {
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
                    if (tentacle->value(q) >= contactThreshold && s.upperField(q) >= contactThreshold)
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
        if (j == before.tentacleIndex.size() || before.tentacleIndex[j] != a.tentacleIndex[i]) continue;
        sum += glm::length(a.tentacleTips[i] - before.tentacleTips[j]) / kTipSpeedStep;
        ++count;
    }
    out.tentacleTipSpeed = count > 0 ? sum / count : 0.0;
    return out;
}

std::shared_ptr<CreatureScene> readCreatures(const Json& root, const std::string& sceneFile,
                                             TrackReader& tracks, DiagnosticSink& sink,
                                             double t0, double t1, double fps) {
    auto c = std::make_shared<CreatureScene>();
    const bool hadErrors = !sink.empty();
    if (root.contains("anemone")) readAnemone(withPreset(root["anemone"], "/anemone", sceneFile, sink), tracks, sink, *c);
    if (root.contains("starfish")) readStarfish(withPreset(root["starfish"], "/starfish", sceneFile, sink), tracks, sink, *c);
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
            c->response = std::make_unique<EscapeResponse>(*c->anemone, settings, c->anemonePosition);
            const CreatureScene& scene = *c;
            c->response->simulate([&scene](double t, const AnemonePose& p) { return scene.touching(t, p); },
                                  t0, t1, step);
            c->findAdhesions(std::max(step, 0.1));
        } catch (const ValueError& e) {
            sink.error(response ? "/response" : "/anemone", e.what());
            return nullptr;
        }
    }
    return c;
}

}  // namespace blobflow
