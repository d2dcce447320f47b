// The .usda writer. The layout follows what Sdf itself writes (usdcat): layer metadata with the doc
// string first, properties before child prims, an attribute's metadata on a declaration of its own
// followed by a separate `.timeSamples` statement. Floats are written in the shortest form that
// reads back to the same float (std::to_chars), so the text is compact, exact and deterministic.
#include "exporters/formats/usd.h"

#include "core/atomic_file.h"

#include <glm/vec3.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <memory>
#include <stdexcept>

namespace blobflow {
namespace {

/// A valid USD identifier ([A-Za-z_][A-Za-z0-9_]*) made from any text; never empty.
std::string sanitizeIdentifier(const std::string& name, const char* fallback) {
    std::string out;
    for (char c : name) {
        const bool ok =
            (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
        out += ok ? c : '_';
    }
    if (out.empty()) out = fallback;
    if (out[0] >= '0' && out[0] <= '9') out.insert(out.begin(), '_');
    return out;
}

/// A double-quoted USD string literal.
std::string quoted(const std::string& text) {
    std::string out = "\"";
    for (char c : text) {
        switch (c) {
            case '"':
                out += "\\\"";
                break;
            case '\\':
                out += "\\\\";
                break;
            case '\n':
                out += "\\n";
                break;
            case '\t':
                out += "\\t";
                break;
            case '\r':
                out += "\\r";
                break;
            default:
                out += c;
        }
    }
    return out + "\"";
}

/// An asset path literal: @path@, or @@@path@@@ when the path holds an @.
std::string assetPath(const std::string& path) {
    if (path.find("@@@") != std::string::npos)
        throw std::invalid_argument("usd: asset path '" + path + "' contains @@@");
    return path.find('@') == std::string::npos ? "@" + path + "@" : "@@@" + path + "@@@";
}

template <typename T>
void appendNumber(std::string& out, T value) {
    char buffer[64];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
    out.append(buffer, result.ptr);
}

std::string numberText(double value) {
    std::string out;
    appendNumber(out, value);
    return out;
}

/// One element of an array: a number, or a tuple "(x, y)", "(x, y, z)".
template <typename T>
void appendElement(std::string& out, T value) {
    appendNumber(out, value);
}

template <glm::length_t L, glm::qualifier Q>
void appendElement(std::string& out, const glm::vec<L, float, Q>& v) {
    out += '(';
    for (glm::length_t i = 0; i < L; ++i) {
        if (i > 0) out += ", ";
        appendNumber(out, v[i]);
    }
    out += ')';
}

/// "[a, b, ...]", polling between the elements.
template <typename T>
void appendArray(std::string& out, const std::vector<T>& values, WritePoll& poll) {
    out += '[';
    for (size_t i = 0; i < values.size(); ++i) {
        poll.step();
        if (i > 0) out += ", ";
        appendElement(out, values[i]);
    }
    out += ']';
}

/// v rounded to a whole number of steps (step > 0; else v as it is), with `round` (std::round,
/// floor or ceil), as a float; never -0.
template <typename Round>
float roundedTo(float v, double step, Round round) {
    if (!(step > 0.0)) return v;
    return float(round(double(v) / step) * step) + 0.0f;
}

float roundedTo(float v, double step) { return roundedToStep(v, step); }

template <glm::length_t L, glm::qualifier Q>
glm::vec<L, float, Q> roundedTo(glm::vec<L, float, Q> v, double step) {
    for (glm::length_t i = 0; i < L; ++i) v[i] = roundedToStep(v[i], step);
    return v;
}

/// appendArray of the values rounded to whole steps (UsdStageSettings::Precision).
template <typename T>
void appendArray(std::string& out, const std::vector<T>& values, WritePoll& poll, double step) {
    if (!(step > 0.0)) return appendArray(out, values, poll);
    out += '[';
    for (size_t i = 0; i < values.size(); ++i) {
        poll.step();
        if (i > 0) out += ", ";
        appendElement(out, roundedTo(values[i], step));
    }
    out += ']';
}

/// Builds the text with indentation, four spaces a level as Sdf writes it.
class UsdaText {
public:
    explicit UsdaText(int depth = 0) : mDepth(depth) {}
    void line(const std::string& text) {
        if (!text.empty()) mOut.append(4 * static_cast<size_t>(mDepth), ' ');
        mOut += text;
        mOut += '\n';
    }
    void open(const std::string& text) {  // "text" then "{", one level deeper
        line(text);
        enter();
    }
    void enter() {
        line("{");
        ++mDepth;
    }
    void close() {
        --mDepth;
        line("}");
    }
    /// `TYPE NAME.timeSamples = { frame: value, ... }`, value written by appendValue(out, frame).
    template <typename AppendValue>
    void timeSamples(const std::string& declaration, const std::vector<int>& frameNumbers,
                     AppendValue appendValue) {
        line(declaration + ".timeSamples = {");
        ++mDepth;
        for (size_t i = 0; i < frameNumbers.size(); ++i) {
            mOut.append(4 * static_cast<size_t>(mDepth), ' ');
            appendNumber(mOut, frameNumbers[i]);
            mOut += ": ";
            appendValue(mOut, i);
            mOut += ",\n";
        }
        close();
    }
    std::string take() { return std::move(mOut); }
    void reserve(size_t bytes) { mOut.reserve(bytes); }

private:
    std::string mOut;
    int mDepth = 0;
};

template <class V>
void checkFinite(const std::vector<V>& values, int frame, const char* what) {
    for (const V& v : values)
        for (int k = 0; k < V::length(); ++k)
            if (!std::isfinite(v[k]))
                throw std::invalid_argument("usd: frame " + std::to_string(frame) + ": " + what +
                                            " hold NaN or Inf");
}

/// A frame's mesh checked. @throw std::invalid_argument naming the frame.
void checkFrame(const UsdFrame& f) {
    try {
        validateMesh(f.mesh);
    } catch (const std::invalid_argument& e) {
        throw std::invalid_argument("usd: frame " + std::to_string(f.frame) + ": " + e.what());
    }
    checkFinite(f.mesh.positions, f.frame, "positions");
    checkFinite(f.mesh.normals, f.frame, "normals");
    checkFinite(f.mesh.colors, f.frame, "colors");
    checkFinite(f.mesh.uvs, f.frame, "uvs");
    checkFinite(f.mesh.velocities, f.frame, "velocities");
    checkFinite(f.mesh.rest, f.frame, "rest positions");
    for (float r : f.mesh.roughness)
        if (!std::isfinite(r))
            throw std::invalid_argument("usd: frame " + std::to_string(f.frame) +
                                        ": roughness holds NaN or Inf");
}

/// The optional vertex attributes a Mesh prim declares.
struct MeshAttributes {
    bool normals = false, colors = false, uvs = false, velocities = false, rest = false,
         roughness = false;
    static MeshAttributes declared(const UsdStageSettings& s) {
        return {s.normals, s.colors, s.uvs, s.velocities, s.rest, s.roughness};
    }
};

/// Lines of .usda text, each indented by its depth (4 spaces a level).
struct UsdaLines {
    std::string text;
    void line(int depth, const std::string& s) {
        text.append(4 * static_cast<size_t>(depth), ' ');
        text += s;
        text += '\n';
    }
};

/// Opens a Material prim `primName` at `path` (/ROOT/materials/PRIM, one level deep inside the
/// materials scope) and its UsdPreviewSurface shader, whose inputs follow.
void openPreviewMaterial(UsdaLines& out, const std::string& primName, const std::string& path) {
    out.line(2, "def Material " + quoted(primName));
    out.line(2, "{");
    out.line(3, "token outputs:surface.connect = <" + path + "/surface.outputs:surface>");
    out.line(0, "");
    out.line(3, "def Shader \"surface\"");
    out.line(3, "{");
    out.line(4, "uniform token info:id = \"UsdPreviewSurface\"");
}

/// Closes the UsdPreviewSurface shader that openPreviewMaterial opened, after its inputs.
void closePreviewSurface(UsdaLines& out) {
    out.line(4, "token outputs:surface");
    out.line(3, "}");
}

/// The Material of a Mesh prim, at `path` (/ROOT/materials/PRIM): a UsdPreviewSurface fed by
/// primvar readers (UsdPreviewSurface specification: UsdPrimvarReader_float3 / _float with a
/// string varname).
std::string materialPrim(const std::string& primName, const std::string& path,
                         const MeshAttributes& has, const Translucency& t) {
    UsdaLines out;
    openPreviewMaterial(out, primName, path);
    if (has.colors)
        out.line(
            4, "color3f inputs:diffuseColor.connect = <" + path + "/displayColor.outputs:result>");
    else
        out.line(4, "color3f inputs:diffuseColor = (0.8, 0.8, 0.8)");
    if (t.translucent()) out.line(4, "float inputs:ior = " + numberText(t.ior));
    out.line(4, "float inputs:metallic = 0");
    if (t.translucent()) out.line(4, "float inputs:opacity = " + numberText(1.0 - t.transmission));
    if (has.roughness)
        out.line(4, "float inputs:roughness.connect = <" + path + "/roughness.outputs:result>");
    else
        out.line(4, "float inputs:roughness = 0.5");
    closePreviewSurface(out);
    const auto reader = [&](const char* name, const char* id, const char* type,
                            const char* fallback) {
        out.line(0, "");
        out.line(3, std::string("def Shader ") + quoted(name));
        out.line(3, "{");
        out.line(4, std::string("uniform token info:id = ") + quoted(id));
        out.line(4, std::string(type) + " inputs:fallback = " + fallback);
        out.line(4, "string inputs:varname = " + quoted(name));
        out.line(4, std::string(type) + " outputs:result");
        out.line(3, "}");
    };
    if (has.colors) reader("displayColor", "UsdPrimvarReader_float3", "float3", "(0.8, 0.8, 0.8)");
    if (has.roughness) reader("roughness", "UsdPrimvarReader_float", "float", "0.5");
    out.line(2, "}");
    return out.text;
}

/// The floor's Material, at `path`: a UsdPreviewSurface of its colour and roughness.
std::string floorMaterialPrim(const FloorLook& f, const std::string& path) {
    const auto number = [](double v) {
        std::string out;
        appendNumber(out, float(v));
        return out;
    };
    UsdaLines out;
    openPreviewMaterial(out, f.part, path);
    out.line(4, "color3f inputs:diffuseColor = (" + number(f.color.x) + ", " + number(f.color.y) +
                    ", " + number(f.color.z) + ")");
    out.line(4, "float inputs:metallic = 0");
    out.line(4, "float inputs:roughness = " + number(f.roughness));
    closePreviewSurface(out);
    out.line(2, "}");
    return out.text;
}

/// The floor's Mesh prim, one level deep: one quad facing +Y, without time samples.
std::string floorMeshPrim(const FloorLook& f, const std::string& material) {
    std::string s = "\n    def Mesh " + quoted(f.part);
    if (!material.empty()) s += " (\n        prepend apiSchemas = [\"MaterialBindingAPI\"]\n    )";
    s += "\n    {\n";
    if (!material.empty()) s += "        rel material:binding = <" + material + ">\n";
    s += "        uniform token orientation = \"rightHanded\"\n"
         "        uniform token subdivisionScheme = \"none\"\n";
    s += "        float3[] extent = [";
    appendElement(s, f.corner(0));
    s += ", ";
    appendElement(s, f.corner(2));
    s +=
        "]\n        int[] faceVertexCounts = [4]\n        int[] faceVertexIndices = [0, 1, 2, 3]\n";
    s += "        normal3f[] normals = [(0, 1, 0), (0, 1, 0), (0, 1, 0), (0, 1, 0)] (\n"
         "            interpolation = \"vertex\"\n        )\n        point3f[] points = [";
    for (int i = 0; i < 4; ++i) {
        if (i > 0) s += ", ";
        appendElement(s, f.corner(i));
    }
    return s + "]\n    }\n";
}

/// The materials scope of the root `root`: a Material a Mesh prim (prims[i], of group
/// groups[i]; an empty group: the whole surface), one level deep; the floor's after them.
std::string materialsScope(const std::string& root, const std::vector<std::string>& prims,
                           const std::vector<std::string>& groups, const MeshAttributes& has,
                           const UsdStageSettings& settings) {
    std::string s = "\n    def Scope \"materials\"\n    {\n";
    for (size_t i = 0; i < prims.size(); ++i) {
        if (i > 0) s += "\n";
        const auto t = settings.translucency.find(groups[i]);
        s += materialPrim(prims[i], "/" + root + "/materials/" + prims[i], has,
                          t == settings.translucency.end() ? Translucency{} : t->second);
    }
    if (settings.floor)
        s += "\n" +
             floorMaterialPrim(*settings.floor, "/" + root + "/materials/" + settings.floor->part);
    return s + "    }\n";
}

/// The frames sorted by frame number, each checked (before anything is written).
std::vector<const UsdFrame*> sortedFrames(const std::vector<UsdFrame>& frames) {
    if (frames.empty()) throw std::invalid_argument("usd: no frames to write");
    std::vector<const UsdFrame*> sorted;
    for (const UsdFrame& f : frames) sorted.push_back(&f);
    std::stable_sort(sorted.begin(), sorted.end(),
                     [](const UsdFrame* a, const UsdFrame* b) { return a->frame < b->frame; });
    for (size_t i = 0; i < sorted.size(); ++i) {
        if (i > 0 && sorted[i - 1]->frame == sorted[i]->frame)
            throw std::invalid_argument("usd: frame " + std::to_string(sorted[i]->frame) +
                                        " is given twice");
        checkFrame(*sorted[i]);
    }
    return sorted;
}

/// One Mesh prim's time samples, gathered a frame at a time and copied into the stage at the end.
/// The samples stay in memory up to UsdStageSettings::samplesInMemoryBytes in all (a one-frame
/// clip never leaves it), then go on in temporary files, one per attribute (unlinked as soon as
/// opened: nothing is left behind), so that the stage's writer holds about one frame, not the
/// shot.
class MeshSpool {
public:
    enum Attribute {
        kExtent,
        kCounts,
        kIndices,
        kNormals,
        kPoints,
        kColors,
        kSt,
        kStIndices,
        kVelocities,
        kRest,
        kRoughness,
        kCount
    };

    /// @param interrupter polled as the samples are made (may be null).
    MeshSpool(const std::string& besidePath, const UsdStageSettings& settings,
              openvdb::util::NullInterrupter* interrupter)
        : mBesidePath(besidePath),
          mInMemoryBytes(settings.samplesInMemoryBytes),
          mPrecision(settings.precision),
          mPoll(interrupter) {
        mHas[kNormals] = settings.normals;
        mHas[kColors] = settings.colors;
        mHas[kSt] = settings.uvs;
        mHas[kVelocities] = settings.velocities;
        mHas[kRest] = settings.rest;
        mHas[kRoughness] = settings.roughness;
    }

    /// The samples of one frame's mesh (an empty mesh writes empty arrays).
    void add(int frame, const Mesh& mesh) {
        mHas[kNormals] = mHas[kNormals] || !mesh.normals.empty();
        mHas[kColors] = mHas[kColors] || !mesh.colors.empty();
        mHas[kSt] = mHas[kSt] || !mesh.uvs.empty();
        mHas[kVelocities] = mHas[kVelocities] || !mesh.velocities.empty();
        mHas[kRest] = mHas[kRest] || !mesh.rest.empty();
        mHas[kRoughness] = mHas[kRoughness] || !mesh.roughness.empty();
        const bool empty = mesh.empty();
        sample(kExtent, frame, [&](std::string& out) {
            if (empty) {
                out += "[]";
                return;
            }
            MeshBounds b = meshBounds(mesh);
            const double step = mPrecision.position;  // widened to whole steps: it holds them
            for (int k = 0; k < 3; ++k) {
                b.lo[k] = roundedTo(b.lo[k], step, [](double x) { return std::floor(x); });
                b.hi[k] = roundedTo(b.hi[k], step, [](double x) { return std::ceil(x); });
            }
            out += '[';
            appendElement(out, b.lo);
            out += ", ";
            appendElement(out, b.hi);
            out += ']';
        });
        sample(kCounts, frame,
               [&](std::string& out) { appendArray(out, mesh.faceVertexCounts, mPoll); });
        sample(kIndices, frame,
               [&](std::string& out) { appendArray(out, mesh.faceVertexIndices, mPoll); });
        // An empty mesh keeps its (unused) positions out of the file: every array is empty.
        const auto vec3 = [&](const std::vector<glm::vec3>& values, double step) {
            return [&, step](std::string& out) {
                if (empty)
                    out += "[]";
                else
                    appendArray(out, values, mPoll, step);
            };
        };
        const UsdStageSettings::Precision& at = mPrecision;
        sample(kNormals, frame, vec3(mesh.normals, at.normal));
        sample(kPoints, frame, vec3(mesh.positions, at.position));
        sample(kColors, frame, vec3(mesh.colors, at.color));
        sample(kVelocities, frame, vec3(mesh.velocities, at.velocity));
        sample(kRest, frame, vec3(mesh.rest, at.position));
        sample(kRoughness, frame, [&](std::string& out) {
            if (empty)
                out += "[]";
            else
                appendArray(out, mesh.roughness, mPoll, at.color);
        });
        // Face-varying and indexed: one value per vertex, plus copies for the corners of faces
        // across a uv seam, so that no face interpolates across the whole texture.
        const UvSeamSplit split = !empty && !mesh.uvs.empty() ? splitUvSeams(mesh) : UvSeamSplit{};
        sample(kSt, frame, [&](std::string& out) { appendArray(out, split.uvs, mPoll); });
        sample(kStIndices, frame,
               [&](std::string& out) { appendArray(out, split.cornerIndices, mPoll); });
    }

    /// The prim, as `def Mesh "NAME" { ... }` one level deep (inside the root Xform).
    /// The attributes the prim has.
    MeshAttributes has() const {
        return {mHas[kNormals],    mHas[kColors], mHas[kSt],
                mHas[kVelocities], mHas[kRest],   mHas[kRoughness]};
    }

    /// With `material` (its path; empty: none), bound to it.
    void write(AtomicWriter& out, const std::string& primName, const std::string& material) {
        out.write(meshPrim(primName, MeshPrimText::kStage, has(), material,
                           [&](std::string& text, int attribute, const std::string& declaration) {
                               out.write(text);
                               text.clear();
                               copy(out, static_cast<Attribute>(attribute), declaration);
                           }));
    }

    /// What meshPrim writes: the flattened stage's prim (declarations and samples), the top stage
    /// of value clips (uniforms and declarations with their metadata, no samples), or the clip
    /// manifest (`over` prims declaring the time-varying attributes, nothing else).
    enum class MeshPrimText { kStage, kClipStage, kClipManifest };

    /// The text of one Mesh prim one level deep. samples(text, attribute, declaration) is called
    /// for each time-sampled attribute of kStage, with the text so far (to write it out first).
    template <class Samples>
    static std::string meshPrim(const std::string& primName, MeshPrimText kind,
                                const MeshAttributes& has, const std::string& material,
                                Samples samples) {
        std::string text = kind == MeshPrimText::kClipManifest ? "    over " : "    def Mesh ";
        text += quoted(primName);
        if (!material.empty() && kind != MeshPrimText::kClipManifest)
            text += " (\n        prepend apiSchemas = [\"MaterialBindingAPI\"]\n    )";
        text += "\n    {\n";
        if (!material.empty() && kind != MeshPrimText::kClipManifest)
            text += "        rel material:binding = <" + material + ">\n";
        if (kind != MeshPrimText::kClipManifest)
            text +=
                "        uniform token orientation = \"rightHanded\"\n"
                "        uniform token subdivisionScheme = \"none\"\n";
        // An attribute: its metadata on a declaration of its own, then samples or a declaration.
        const auto attribute = [&](Attribute a, const std::string& declaration,
                                   const char* interpolation) {
            if (interpolation && kind != MeshPrimText::kClipManifest)
                text += declaration + " (\n            interpolation = \"" + interpolation +
                        "\"\n        )\n";
            if (kind == MeshPrimText::kStage)
                samples(text, a, declaration);
            else if (!interpolation || kind == MeshPrimText::kClipManifest)
                text += declaration + "\n";
        };
        attribute(kExtent, "        float3[] extent", nullptr);
        attribute(kCounts, "        int[] faceVertexCounts", nullptr);
        attribute(kIndices, "        int[] faceVertexIndices", nullptr);
        if (has.normals) attribute(kNormals, "        normal3f[] normals", "vertex");
        attribute(kPoints, "        point3f[] points", nullptr);
        if (has.colors) attribute(kColors, "        color3f[] primvars:displayColor", "vertex");
        // PointBased's velocities: scene units a second, one per point, at the points' times
        // (renderers motion blur a mesh whose topology changes from them).
        if (has.velocities) attribute(kVelocities, "        vector3f[] velocities", nullptr);
        if (has.rest) attribute(kRest, "        point3f[] primvars:rest", "vertex");
        if (has.roughness) attribute(kRoughness, "        float[] primvars:roughness", "vertex");
        if (has.uvs) {
            attribute(kSt, "        texCoord2f[] primvars:st", "faceVarying");
            attribute(kStIndices, "        int[] primvars:st:indices", nullptr);
        }
        return text + "    }\n";
    }

private:
    /// `        FRAME: VALUE,` (three levels deep, as Sdf writes a time sample).
    template <class AppendValue>
    void sample(Attribute a, int frame, AppendValue append) {
        // Made in place at the end of the attribute's text, or in mLine to go to its file.
        std::string& text = mSpooled ? mLine : mSamples[a].text;
        if (mSpooled) text.clear();
        const size_t start = text.size();
        text.append(12, ' ');
        appendNumber(text, frame);
        text += ": ";
        append(text);
        text += ",\n";
        if (mSpooled) {
            mSamples[a].file->write(text);
            return;
        }
        mTextBytes += text.size() - start;
        if (mTextBytes <= mInMemoryBytes) return;
        for (Samples& samples : mSamples) {
            samples.file = std::make_unique<SpoolFile>(mBesidePath);
            samples.file->write(samples.text);
            std::string().swap(samples.text);  // give the memory back
        }
        mSpooled = true;
    }

    /// `DECLARATION.timeSamples = { ...samples... }`.
    void copy(AtomicWriter& out, Attribute a, const std::string& declaration) {
        out.write(declaration + ".timeSamples = {\n");
        if (mSpooled)
            out.append(*mSamples[a].file);
        else
            out.write(mSamples[a].text);
        out.write("        }\n");
    }

    /// An attribute's samples so far: in text, or (once spooled) all in file.
    struct Samples {
        std::string text;
        std::unique_ptr<SpoolFile> file;
    };
    std::string mBesidePath;
    size_t mInMemoryBytes;
    UsdStageSettings::Precision mPrecision;
    Samples mSamples[kCount];
    size_t mTextBytes = 0;  ///< in the texts, before spooling
    bool mSpooled = false;
    bool mHas[kCount] = {};
    std::string mLine;
    WritePoll mPoll;
};

/// A distinct USD identifier for each group's Mesh prim, none of them "volume".
std::vector<std::string> groupPrimNames(const std::vector<std::string>& groups) {
    std::vector<std::string> taken = {"volume"}, out;
    for (const std::string& g : groups) {
        const std::string base = sanitizeIdentifier(g, "part");
        std::string name = base;
        for (int k = 2; std::find(taken.begin(), taken.end(), name) != taken.end(); ++k)
            name = base + "_" + std::to_string(k);
        taken.push_back(name);
        out.push_back(name);
    }
    return out;
}

/// One OpenVDBAsset of the Volume: a grid name in every frame's file.
struct VolumeField {
    std::string prim;        ///< prim name and field:NAME relationship (a USD identifier)
    std::string gridName;    ///< fieldName: the grid's name in the .vdb
    std::string fieldClass;  ///< empty: not written
    std::string dataType;    ///< empty: not written
    std::string roleHint;    ///< vectorDataRoleHint; empty: not written
};

/// The Volume prim: with its samples (assets and frameNumbers), or as MeshSpool::meshPrim's
/// kClipStage (declared, no samples) and kClipManifest (only the time-varying filePath).
void writeVolume(UsdaText& text, const std::vector<std::string>& assets,
                 const std::vector<int>& frameNumbers, const std::string& volumePath,
                 const UsdStageSettings& settings,
                 MeshSpool::MeshPrimText kind = MeshSpool::MeshPrimText::kStage) {
    using Kind = MeshSpool::MeshPrimText;
    std::vector<VolumeField> fields = {{sanitizeIdentifier(settings.vdbGridName, "surface"),
                                        settings.vdbGridName, settings.vdbFieldClass,
                                        settings.vdbFieldDataType, ""}};
    if (settings.vdbDensity) fields.push_back({"density", "density", "fogVolume", "float", ""});
    if (settings.vdbVelocity) fields.push_back({"vel", "vel", "", "float3", "Vector"});
    const bool manifest = kind == Kind::kClipManifest;
    text.line("");
    text.open(manifest ? "over \"volume\"" : "def Volume \"volume\"");
    if (!manifest)
        for (const VolumeField& f : fields)
            text.line("rel field:" + f.prim + " = <" + volumePath + "/" + f.prim + ">");
    for (size_t i = 0; i < fields.size(); ++i) {
        const VolumeField& f = fields[i];
        if (!manifest || i > 0) text.line("");
        text.open((manifest ? "over " : "def OpenVDBAsset ") + quoted(f.prim));
        if (!manifest) {
            if (!f.fieldClass.empty()) text.line("token fieldClass = " + quoted(f.fieldClass));
            if (!f.dataType.empty()) text.line("token fieldDataType = " + quoted(f.dataType));
            text.line("token fieldName = " + quoted(f.gridName));
            if (!f.roleHint.empty()) text.line("token vectorDataRoleHint = " + quoted(f.roleHint));
        }
        if (kind == Kind::kStage)
            text.timeSamples("asset filePath", frameNumbers,
                             [&](std::string& out, size_t i) { out += assets[i]; });
        else
            text.line("asset filePath");
        text.close();
    }
    text.close();
}

/// @throw std::invalid_argument unless framesPerSecond is finite and > 0.
void checkFramesPerSecond(const UsdStageSettings& settings) {
    if (!(settings.framesPerSecond > 0.0) || !std::isfinite(settings.framesPerSecond))
        throw std::invalid_argument("usd: framesPerSecond must be > 0, got " +
                                    numberText(settings.framesPerSecond));
}

/// The layer's metadata, as Sdf writes it, and the blank line after it.
UsdaText layerHead(const UsdStageSettings& settings, const std::string& doc, int first, int last) {
    const std::string fps = numberText(settings.framesPerSecond);
    UsdaText head;
    head.line("#usda 1.0");
    head.line("(");
    head.line("    doc = " + quoted(doc));
    head.line("    defaultPrim = " + quoted(sanitizeIdentifier(settings.sceneName, "scene")));
    head.line("    endTimeCode = " + std::to_string(last));
    head.line("    framesPerSecond = " + fps);
    head.line("    metersPerUnit = 1");
    head.line("    startTimeCode = " + std::to_string(first));
    head.line("    timeCodesPerSecond = " + fps);
    head.line("    upAxis = \"Y\"");
    head.line(")");
    head.line("");
    return head;
}

/// The Mesh prims' names: "surface_mesh" without parts, else one per part, sorted by name, made
/// distinct identifiers (as UsdStageWriter names its group prims).
std::vector<std::string> meshPrimNames(std::vector<std::string> parts) {
    if (parts.empty()) return {"surface_mesh"};
    std::sort(parts.begin(), parts.end());
    parts.erase(std::unique(parts.begin(), parts.end()), parts.end());
    return groupPrimNames(parts);
}

}  // namespace

float roundedToStep(float v, double step) {
    return roundedTo(v, step, [](double x) { return std::round(x); });
}

UsdStageSettings::Precision usdPrecision(double voxelSize, double framesPerSecond) {
    UsdStageSettings::Precision p;
    if (!(voxelSize > 0.0 && framesPerSecond > 0.0)) return p;  // unknown: every float exactly
    const auto powerOfTenAtMost = [](double x) {
        return std::pow(10.0, std::floor(std::log10(x)));
    };
    p.position = powerOfTenAtMost(voxelSize / 64.0);
    p.velocity = powerOfTenAtMost(voxelSize * framesPerSecond / 64.0);  // a 64th of a voxel a frame
    p.normal = 1e-4;
    p.color = 1e-4;
    return p;
}

struct UsdStageWriter::Impl {
    std::string path;
    UsdStageSettings settings;
    openvdb::util::NullInterrupter* interrupter = nullptr;
    FileSync sync = FileSync::BeforeRename;
    std::vector<int> frames;
    /// The frames with a .vdb and its asset literal: a frame without one has no Volume sample
    /// (an empty asset path @@ would show no volume there, and say nothing of why).
    std::vector<int> volumeFrames;
    std::vector<std::string> assets;
    bool anyVdb = false;
    /// Meshes without groups make one prim "surface_mesh"; with groups, one per group. Which, is
    /// known at the first frame with faces; frames before it (no faces) are backfilled.
    enum class Mode { kUnknown, kWhole, kGroups } mode = Mode::kUnknown;
    int groupedFrame = 0, ungroupedFrame = 0;  ///< the first frame of each kind, for the error
    std::unique_ptr<MeshSpool> whole;
    std::map<std::string, std::unique_ptr<MeshSpool>> groups;  ///< sorted by name

    std::unique_ptr<MeshSpool> newSpool() {
        auto spool = std::make_unique<MeshSpool>(path, settings, interrupter);
        for (int f : frames) spool->add(f, Mesh{});  // the frames before it had none of it
        return spool;
    }
    MeshSpool& group(const std::string& name) {
        std::unique_ptr<MeshSpool>& spool = groups[name];
        if (!spool) spool = newSpool();
        return *spool;
    }
};

UsdStageWriter::UsdStageWriter(std::string path, UsdStageSettings settings,
                               openvdb::util::NullInterrupter* interrupter, FileSync sync)
    : mImpl(std::make_unique<Impl>()) {
    checkFramesPerSecond(settings);
    mImpl->interrupter = interrupter;
    mImpl->sync = sync;
    mImpl->path = std::move(path);
    mImpl->settings = std::move(settings);
    if (!mImpl->settings.partNames.empty()) {
        // Fixed parts: a prim each from the start, whatever the frames hold.
        mImpl->mode = Impl::Mode::kGroups;
        for (const std::string& name : mImpl->settings.partNames) mImpl->group(name);
    }
    mImpl->anyVdb = mImpl->settings.volume;
}

UsdStageWriter::~UsdStageWriter() = default;

void UsdStageWriter::add(const UsdFrame& f) {
    Impl& m = *mImpl;
    if (!m.frames.empty() && f.frame <= m.frames.back())
        throw std::invalid_argument(
            f.frame == m.frames.back()
                ? "usd: frame " + std::to_string(f.frame) + " is given twice"
                : "usd: frame " + std::to_string(f.frame) + " comes after frame " +
                      std::to_string(m.frames.back()));
    checkFrame(f);
    const std::string asset = f.vdbPath.empty() ? std::string() : assetPath(f.vdbPath);
    const Mesh& mesh = f.mesh;
    const bool grouped = !mesh.groupNames.empty();
    if (grouped && !m.groupedFrame) m.groupedFrame = f.frame;
    if (!grouped && !mesh.empty() && !m.ungroupedFrame) m.ungroupedFrame = f.frame;
    if (m.groupedFrame && m.ungroupedFrame)
        throw std::invalid_argument(
            "usd: frame " + std::to_string(m.ungroupedFrame) + " has no face groups but frame " +
            std::to_string(m.groupedFrame) + " has: mesh every frame with the same version");
    if (!m.settings.partNames.empty() && !grouped && !mesh.empty())
        throw std::invalid_argument("usd: frame " + std::to_string(f.frame) +
                                    " has faces but no groups, and the stage has parts");
    if (m.mode == Impl::Mode::kUnknown && !mesh.empty())
        m.mode = grouped ? Impl::Mode::kGroups : Impl::Mode::kWhole;
    if (m.mode == Impl::Mode::kWhole) {
        if (!m.whole) m.whole = m.newSpool();
        m.whole->add(f.frame, mesh);
    } else {
        // Every group so far gets this frame's faces of it (none: empty arrays).
        const std::vector<std::string>& parts = m.settings.partNames;
        for (const std::string& name : mesh.groupNames) {
            if (!parts.empty() && std::find(parts.begin(), parts.end(), name) == parts.end())
                throw std::invalid_argument("usd: frame " + std::to_string(f.frame) +
                                            " has faces of \"" + name +
                                            "\", which is not one of the stage's parts");
            m.group(name);
        }
        for (auto& [name, spool] : m.groups) {
            const auto it = std::find(mesh.groupNames.begin(), mesh.groupNames.end(), name);
            if (it == mesh.groupNames.end())
                spool->add(f.frame, Mesh{});
            else
                spool->add(f.frame,
                           groupSubmesh(mesh, static_cast<int>(it - mesh.groupNames.begin())));
        }
    }
    m.frames.push_back(f.frame);
    if (!asset.empty()) {
        m.volumeFrames.push_back(f.frame);
        m.assets.push_back(asset);
    }
    m.anyVdb = m.anyVdb || !f.vdbPath.empty();
}

std::string UsdStageWriter::finish() {
    Impl& m = *mImpl;
    if (m.frames.empty()) throw std::invalid_argument("usd: no frames to write");
    if (m.mode != Impl::Mode::kGroups && m.groups.empty() && !m.whole) m.whole = m.newSpool();
    const UsdStageSettings& settings = m.settings;
    const std::string root = sanitizeIdentifier(settings.sceneName, "scene");
    const std::string first = std::to_string(m.frames.front());
    const std::string last = std::to_string(m.frames.back());

    UsdaText head = layerHead(
        settings,
        "blobflow stage of scene '" + settings.sceneName + "', frames " + first + "-" + last,
        m.frames.front(), m.frames.back());
    head.line("def Xform " + quoted(root) + " (");
    head.line("    kind = \"component\"");
    head.line(")");
    head.line("{");
    UsdaText volume(1);  // one level deep, inside the root
    if (m.anyVdb) writeVolume(volume, m.assets, m.volumeFrames, "/" + root + "/volume", settings);

    AtomicWriter out(m.path, m.interrupter, m.sync);
    out.write(head.take());
    const auto material = [&](const std::string& prim) {
        return settings.materials ? "/" + root + "/materials/" + prim : std::string();
    };
    std::vector<std::string> names, prims;
    MeshAttributes has;
    if (m.whole) {
        names = {""};
        prims = {"surface_mesh"};
        has = m.whole->has();
        m.whole->write(out, prims[0], material(prims[0]));
    } else {
        for (const auto& [name, spool] : m.groups) names.push_back(name);
        prims = groupPrimNames(names);
        size_t g = 0;
        for (auto& [name, spool] : m.groups) {
            if (g > 0) out.write("\n");
            const MeshAttributes h = spool->has();
            has.colors = has.colors || h.colors;
            has.roughness = has.roughness || h.roughness;
            spool->write(out, prims[g], material(prims[g]));
            ++g;
        }
    }
    if (settings.floor) out.write(floorMeshPrim(*settings.floor, material(settings.floor->part)));
    if (settings.materials) out.write(materialsScope(root, prims, names, has, settings));
    out.write(volume.take() + "}\n");
    return out.commit();
}

std::string writeUsdStage(const std::string& path, const std::vector<UsdFrame>& frames,
                          const UsdStageSettings& settings,
                          openvdb::util::NullInterrupter* interrupter, FileSync sync) {
    checkFramesPerSecond(settings);
    const std::vector<const UsdFrame*> sorted = sortedFrames(frames);
    UsdStageWriter writer(path, settings, interrupter, sync);
    for (const UsdFrame* f : sorted) writer.add(*f);
    return writer.finish();
}

void writeUsdClipStage(const std::string& path, const std::string& manifestPath,
                       const std::string& manifestAssetPath, const std::vector<UsdClipRef>& clips,
                       const UsdStageSettings& settings) {
    using Kind = MeshSpool::MeshPrimText;
    checkFramesPerSecond(settings);
    if (clips.empty()) throw std::invalid_argument("usd: no clips to write");
    for (size_t i = 1; i < clips.size(); ++i)
        if (clips[i].frame <= clips[i - 1].frame)
            throw std::invalid_argument("usd: clip of frame " + std::to_string(clips[i].frame) +
                                        " comes after frame " + std::to_string(clips[i - 1].frame));
    const std::string root = sanitizeIdentifier(settings.sceneName, "scene");
    const std::vector<std::string> prims = meshPrimNames(settings.partNames);
    std::vector<std::string> groups = settings.partNames;  // prims[i]'s group (as meshPrimNames)
    std::sort(groups.begin(), groups.end());
    groups.erase(std::unique(groups.begin(), groups.end()), groups.end());
    if (groups.empty()) groups = {""};
    const int first = clips.front().frame, last = clips.back().frame;
    const auto pairs = [&](auto second) {
        std::string out = "[";
        for (size_t i = 0; i < clips.size(); ++i)
            out += (i ? ", (" : "(") + std::to_string(clips[i].frame) + ", " + second(i) + ")";
        return out + "]";
    };
    std::string assets = "[";
    for (size_t i = 0; i < clips.size(); ++i)
        assets += (i ? ", " : "") + assetPath(clips[i].assetPath);
    assets += "]";

    // The top stage: the prims, their uniforms and declarations, and the clip set on the root.
    UsdaText stage = layerHead(settings,
                               "blobflow stage of scene '" + settings.sceneName + "', frames " +
                                   std::to_string(first) + "-" + std::to_string(last) +
                                   ": each frame's samples in a value clip of its own",
                               first, last);
    stage.line("def Xform " + quoted(root) + " (");
    stage.line("    clips = {");
    stage.line("        dictionary default = {");
    stage.line("            double2[] active = " +
               pairs([](size_t i) { return std::to_string(i); }));
    stage.line("            asset[] assetPaths = " + assets);
    stage.line("            asset manifestAssetPath = " + assetPath(manifestAssetPath));
    stage.line("            string primPath = " + quoted("/" + root));
    stage.line("            double2[] times = " +
               pairs([&](size_t i) { return std::to_string(clips[i].frame); }));
    stage.line("        }");
    stage.line("    }");
    stage.line("    kind = \"component\"");
    stage.line(")");
    stage.line("{");
    // The clip manifest: every attribute the clips hold samples of, declared, nothing more.
    UsdaText manifest;
    manifest.line("#usda 1.0");
    manifest.line("(");
    manifest.line("    doc = " + quoted("blobflow clip manifest of scene '" + settings.sceneName +
                                        "': the time-varying attributes of its value clips"));
    manifest.line(")");
    manifest.line("");
    manifest.line("over " + quoted(root));
    manifest.line("{");
    const auto noSamples = [](std::string&, int, const std::string&) {};
    std::string stageText = stage.take(), manifestText = manifest.take();
    for (size_t g = 0; g < prims.size(); ++g) {
        if (g > 0) stageText += "\n", manifestText += "\n";
        const std::string material =
            settings.materials ? "/" + root + "/materials/" + prims[g] : std::string();
        stageText += MeshSpool::meshPrim(prims[g], Kind::kClipStage,
                                         MeshAttributes::declared(settings), material, noSamples);
        manifestText += MeshSpool::meshPrim(prims[g], Kind::kClipManifest,
                                            MeshAttributes::declared(settings), "", noSamples);
    }
    if (settings.floor)
        stageText += floorMeshPrim(
            *settings.floor,
            settings.materials ? "/" + root + "/materials/" + settings.floor->part : std::string());
    if (settings.materials)
        stageText +=
            materialsScope(root, prims, groups, MeshAttributes::declared(settings), settings);
    if (settings.volume) {
        UsdaText stageVolume(1), manifestVolume(1);
        writeVolume(stageVolume, {}, {}, "/" + root + "/volume", settings, Kind::kClipStage);
        writeVolume(manifestVolume, {}, {}, "/" + root + "/volume", settings, Kind::kClipManifest);
        stageText += stageVolume.take();
        manifestText += manifestVolume.take();
    }
    // The manifest first: a stage is never left naming a manifest that is not there.
    writeFileAtomically(manifestPath, manifestText + "}\n");
    writeFileAtomically(path, stageText + "}\n");
}

}  // namespace blobflow
