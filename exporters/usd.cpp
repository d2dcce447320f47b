// The .usda writer. The layout follows what Sdf itself writes (usdcat): layer metadata with the doc
// string first, properties before child prims, an attribute's metadata on a declaration of its own
// followed by a separate `.timeSamples` statement. Floats are written in the shortest form that
// reads back to the same float (std::to_chars), so the text is compact, exact and deterministic.
#include "exporters/usd.h"

#include "exporters/atomic_file.h"

#include <glm/vec3.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

namespace blobflow {
namespace {

/// A valid USD identifier ([A-Za-z_][A-Za-z0-9_]*) made from any text; never empty.
std::string sanitizeIdentifier(const std::string& name, const char* fallback) {
    std::string out;
    for (char c : name) {
        const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                        (c >= '0' && c <= '9') || c == '_';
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
            case '"': out += "\\\""; break;
            case '\\': out += "\\\\"; break;
            case '\n': out += "\\n"; break;
            case '\t': out += "\\t"; break;
            case '\r': out += "\\r"; break;
            default: out += c;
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

void appendVec3(std::string& out, const glm::vec3& v) {
    out += '(';
    appendNumber(out, v.x);
    out += ", ";
    appendNumber(out, v.y);
    out += ", ";
    appendNumber(out, v.z);
    out += ')';
}

void appendArray(std::string& out, const std::vector<glm::vec3>& values) {
    out += '[';
    for (size_t i = 0; i < values.size(); ++i) {
        if (i > 0) out += ", ";
        appendVec3(out, values[i]);
    }
    out += ']';
}

void appendArray(std::string& out, const std::vector<glm::vec2>& values) {
    out += '[';
    for (size_t i = 0; i < values.size(); ++i) {
        if (i > 0) out += ", ";
        out += '(';
        appendNumber(out, values[i].x);
        out += ", ";
        appendNumber(out, values[i].y);
        out += ')';
    }
    out += ']';
}

void appendArray(std::string& out, const std::vector<int>& values) {
    out += '[';
    for (size_t i = 0; i < values.size(); ++i) {
        if (i > 0) out += ", ";
        appendNumber(out, values[i]);
    }
    out += ']';
}

/// Builds the text with indentation, four spaces a level as Sdf writes it.
class UsdaText {
public:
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

/// The frames sorted by frame number, each checked.
std::vector<const UsdFrame*> sortedFrames(const std::vector<UsdFrame>& frames) {
    if (frames.empty()) throw std::invalid_argument("usd: no frames to write");
    std::vector<const UsdFrame*> sorted;
    for (const UsdFrame& f : frames) sorted.push_back(&f);
    std::stable_sort(sorted.begin(), sorted.end(),
                     [](const UsdFrame* a, const UsdFrame* b) { return a->frame < b->frame; });
    for (size_t i = 0; i < sorted.size(); ++i) {
        const UsdFrame& f = *sorted[i];
        if (i > 0 && sorted[i - 1]->frame == f.frame)
            throw std::invalid_argument("usd: frame " + std::to_string(f.frame) +
                                        " is given twice");
        try {
            validateMesh(f.mesh);
        } catch (const std::invalid_argument& e) {
            throw std::invalid_argument("usd: frame " + std::to_string(f.frame) + ": " +
                                        e.what());
        }
        checkFinite(f.mesh.positions, f.frame, "positions");
        checkFinite(f.mesh.normals, f.frame, "normals");
        checkFinite(f.mesh.colors, f.frame, "colors");
        checkFinite(f.mesh.uvs, f.frame, "uvs");
    }
    return sorted;
}

/// One Mesh prim, a mesh per time sample (frameNumbers[i] is meshes[i]'s).
void writeMesh(UsdaText& text, const std::string& primName, const std::vector<const Mesh*>& meshes,
               const std::vector<int>& frameNumbers) {
    const auto any = [&](auto member) {
        return std::any_of(meshes.begin(), meshes.end(),
                           [&](const Mesh* m) { return !(m->*member).empty(); });
    };
    // An empty mesh keeps its (unused) positions out of the file: every array is empty.
    const auto mesh = [&](size_t i) -> const Mesh& { return *meshes[i]; };
    const auto vec3Samples = [&](std::vector<glm::vec3> Mesh::*member) {
        return [&, member](std::string& out, size_t i) {
            if (mesh(i).empty()) out += "[]";
            else appendArray(out, mesh(i).*member);
        };
    };

    text.open("def Mesh " + quoted(primName));
    text.line("uniform token orientation = \"rightHanded\"");
    text.line("uniform token subdivisionScheme = \"none\"");
    text.timeSamples("float3[] extent", frameNumbers, [&](std::string& out, size_t i) {
        if (mesh(i).empty()) {
            out += "[]";
            return;
        }
        const MeshBounds b = meshBounds(mesh(i));
        out += '[';
        appendVec3(out, b.lo);
        out += ", ";
        appendVec3(out, b.hi);
        out += ']';
    });
    text.timeSamples("int[] faceVertexCounts", frameNumbers, [&](std::string& out, size_t i) {
        appendArray(out, mesh(i).faceVertexCounts);
    });
    text.timeSamples("int[] faceVertexIndices", frameNumbers, [&](std::string& out, size_t i) {
        appendArray(out, mesh(i).faceVertexIndices);
    });
    if (any(&Mesh::normals)) {
        text.line("normal3f[] normals (");
        text.line("    interpolation = \"vertex\"");
        text.line(")");
        text.timeSamples("normal3f[] normals", frameNumbers, vec3Samples(&Mesh::normals));
    }
    text.timeSamples("point3f[] points", frameNumbers, vec3Samples(&Mesh::positions));
    if (any(&Mesh::colors)) {
        text.line("color3f[] primvars:displayColor (");
        text.line("    interpolation = \"vertex\"");
        text.line(")");
        text.timeSamples("color3f[] primvars:displayColor", frameNumbers,
                         vec3Samples(&Mesh::colors));
    }
    if (any(&Mesh::uvs)) {
        // Face-varying and indexed: one value per vertex, plus copies for the corners of faces
        // across a uv seam, so that no face interpolates across the whole texture.
        std::vector<UvSeamSplit> splits(meshes.size());
        for (size_t i = 0; i < meshes.size(); ++i)
            if (!mesh(i).empty() && !mesh(i).uvs.empty()) splits[i] = splitUvSeams(mesh(i));
        text.line("texCoord2f[] primvars:st (");
        text.line("    interpolation = \"faceVarying\"");
        text.line(")");
        text.timeSamples("texCoord2f[] primvars:st", frameNumbers,
                         [&](std::string& out, size_t i) { appendArray(out, splits[i].uvs); });
        text.timeSamples(
            "int[] primvars:st:indices", frameNumbers,
            [&](std::string& out, size_t i) { appendArray(out, splits[i].cornerIndices); });
    }
    text.close();
}

/// The group names of all frames' meshes, sorted, so that the prims' order depends neither on
/// the frames given nor on the order of faces. Empty when no mesh has groups.
/// @throw std::invalid_argument when some frames' meshes have groups and another, with faces,
/// has none (caches meshed by different versions).
std::vector<std::string> groupNamesOf(const std::vector<const UsdFrame*>& frames) {
    std::vector<std::string> names;
    const UsdFrame* grouped = nullptr;
    for (const UsdFrame* f : frames) {
        if (!f->mesh.groupNames.empty()) grouped = f;
        for (const std::string& n : f->mesh.groupNames)
            if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
    }
    for (const UsdFrame* f : frames)
        if (grouped && !f->mesh.empty() && f->mesh.faceGroups.empty())
            throw std::invalid_argument("usd: frame " + std::to_string(f->frame) +
                                        " has no face groups but frame " +
                                        std::to_string(grouped->frame) +
                                        " has: mesh every frame with the same version");
    std::sort(names.begin(), names.end());
    return names;
}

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

/// The meshes: one Mesh prim "surface_mesh" of the whole surface, or one per face group (per
/// creature) with the faces of that group in each frame (an empty mesh where it has none).
void writeMeshes(UsdaText& text, const std::vector<const UsdFrame*>& frames,
                 const std::vector<int>& frameNumbers) {
    const std::vector<std::string> groups = groupNamesOf(frames);
    if (groups.empty()) {
        std::vector<const Mesh*> meshes;
        for (const UsdFrame* f : frames) meshes.push_back(&f->mesh);
        writeMesh(text, "surface_mesh", meshes, frameNumbers);
        return;
    }
    const std::vector<std::string> prims = groupPrimNames(groups);
    for (size_t g = 0; g < groups.size(); ++g) {
        std::vector<Mesh> parts(frames.size());
        std::vector<const Mesh*> meshes;
        for (size_t i = 0; i < frames.size(); ++i) {
            const Mesh& m = frames[i]->mesh;
            const auto it = std::find(m.groupNames.begin(), m.groupNames.end(), groups[g]);
            if (it != m.groupNames.end())
                parts[i] = groupSubmesh(m, static_cast<int>(it - m.groupNames.begin()));
            meshes.push_back(&parts[i]);
        }
        if (g > 0) text.line("");
        writeMesh(text, prims[g], meshes, frameNumbers);
    }
}

/// One OpenVDBAsset of the Volume: a grid name in every frame's file.
struct VolumeField {
    std::string prim;       ///< prim name and field:NAME relationship (a USD identifier)
    std::string gridName;   ///< fieldName: the grid's name in the .vdb
    std::string fieldClass; ///< empty: not written
    std::string dataType;   ///< empty: not written
};

void writeVolume(UsdaText& text, const std::vector<const UsdFrame*>& frames,
                 const std::vector<int>& frameNumbers, const std::string& volumePath,
                 const UsdStageSettings& settings) {
    std::vector<VolumeField> fields = {{sanitizeIdentifier(settings.vdbGridName, "surface"),
                                        settings.vdbGridName, settings.vdbFieldClass,
                                        settings.vdbFieldDataType}};
    if (settings.vdbDensity) fields.push_back({"density", "density", "fogVolume", "float"});
    std::vector<std::string> assets;  // built first: a bad path throws before anything is kept
    for (const UsdFrame* f : frames) assets.push_back(assetPath(f->vdbPath));
    text.line("");
    text.open("def Volume \"volume\"");
    for (const VolumeField& f : fields)
        text.line("rel field:" + f.prim + " = <" + volumePath + "/" + f.prim + ">");
    for (const VolumeField& f : fields) {
        text.line("");
        text.open("def OpenVDBAsset " + quoted(f.prim));
        if (!f.fieldClass.empty()) text.line("token fieldClass = " + quoted(f.fieldClass));
        if (!f.dataType.empty()) text.line("token fieldDataType = " + quoted(f.dataType));
        text.line("token fieldName = " + quoted(f.gridName));
        text.timeSamples("asset filePath", frameNumbers,
                         [&](std::string& out, size_t i) { out += assets[i]; });
        text.close();
    }
    text.close();
}

}  // namespace

void writeUsdStage(const std::string& path, const std::vector<UsdFrame>& frames,
                   const UsdStageSettings& settings) {
    if (!(settings.framesPerSecond > 0.0) || !std::isfinite(settings.framesPerSecond))
        throw std::invalid_argument("usd: framesPerSecond must be > 0, got " +
                                    numberText(settings.framesPerSecond));
    const std::vector<const UsdFrame*> sorted = sortedFrames(frames);
    std::vector<int> frameNumbers;
    for (const UsdFrame* f : sorted) frameNumbers.push_back(f->frame);
    const std::string root = sanitizeIdentifier(settings.sceneName, "scene");
    const std::string fps = numberText(settings.framesPerSecond);
    const std::string first = std::to_string(frameNumbers.front());
    const std::string last = std::to_string(frameNumbers.back());

    UsdaText text;
    // The arrays' text at a generous size per number, so that the text is not copied as it grows
    // (for a final-quality frame, 15 MB).
    size_t numbers = 0;
    for (const UsdFrame* f : sorted)
        numbers += 3 * (f->mesh.positions.size() + f->mesh.normals.size() + f->mesh.colors.size()) +
                   2 * f->mesh.uvs.size() + f->mesh.faceVertexIndices.size() + f->mesh.faceVertexCounts.size();
    text.reserve(4096 + 14 * numbers);
    text.line("#usda 1.0");
    text.line("(");
    text.line("    doc = " + quoted("blobflow stage of scene '" + settings.sceneName +
                                    "', frames " + first + "-" + last));
    text.line("    defaultPrim = " + quoted(root));
    text.line("    endTimeCode = " + last);
    text.line("    framesPerSecond = " + fps);
    text.line("    metersPerUnit = 1");
    text.line("    startTimeCode = " + first);
    text.line("    timeCodesPerSecond = " + fps);
    text.line("    upAxis = \"Y\"");
    text.line(")");
    text.line("");
    text.line("def Xform " + quoted(root) + " (");
    text.line("    kind = \"component\"");
    text.line(")");
    text.enter();
    writeMeshes(text, sorted, frameNumbers);
    const bool anyVdb = std::any_of(sorted.begin(), sorted.end(),
                                    [](const UsdFrame* f) { return !f->vdbPath.empty(); });
    if (anyVdb) writeVolume(text, sorted, frameNumbers, "/" + root + "/volume", settings);
    text.close();
    const std::string out = text.take();
    writeFileAtomically(path, out);
}

}  // namespace blobflow
