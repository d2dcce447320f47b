#include "exporters/formats/obj.h"

#include "core/atomic_file.h"
#include "core/io_error.h"

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <string>

namespace blobflow {

std::string writeObj(const std::string& path, const Mesh& mesh,
                     openvdb::util::NullInterrupter* interrupter, FileSync sync) {
    WritePoll poll(interrupter);
    std::string out;
    out.reserve(mesh.positions.size() * 64 + mesh.faceVertexIndices.size() * 16);
    out += "# blobflow mesh cache\n";
    char buf[160];
    const bool colors = !mesh.colors.empty();
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        poll.step();
        const glm::vec3& p = mesh.positions[i];
        if (colors) {
            const glm::vec3& c = mesh.colors[i];
            std::snprintf(buf, sizeof buf, "v %.9g %.9g %.9g %.9g %.9g %.9g\n", p.x, p.y, p.z, c.x,
                          c.y, c.z);
        } else {
            std::snprintf(buf, sizeof buf, "v %.9g %.9g %.9g\n", p.x, p.y, p.z);
        }
        out += buf;
    }
    for (const glm::vec2& t : mesh.uvs) {
        poll.step();
        std::snprintf(buf, sizeof buf, "vt %.9g %.9g\n", t.x, t.y);
        out += buf;
    }
    for (const glm::vec3& n : mesh.normals) {
        poll.step();
        std::snprintf(buf, sizeof buf, "vn %.9g %.9g %.9g\n", n.x, n.y, n.z);
        out += buf;
    }
    const bool normals = !mesh.normals.empty();
    const bool uvs = !mesh.uvs.empty();
    size_t offset = 0;
    int group = -1;
    for (size_t f = 0; f < mesh.faceVertexCounts.size(); ++f) {
        poll.step();
        const int count = mesh.faceVertexCounts[f];
        if (!mesh.faceGroups.empty() && mesh.faceGroups[f] != group) {
            group = mesh.faceGroups[f];
            out += "g " + mesh.groupNames.at(static_cast<size_t>(group)) + "\n";
        }
        out += 'f';
        for (int i = 0; i < count; ++i) {
            const int v = mesh.faceVertexIndices[offset + i] + 1;
            if (normals && uvs)
                std::snprintf(buf, sizeof buf, " %d/%d/%d", v, v, v);
            else if (normals)
                std::snprintf(buf, sizeof buf, " %d//%d", v, v);
            else if (uvs)
                std::snprintf(buf, sizeof buf, " %d/%d", v, v);
            else
                std::snprintf(buf, sizeof buf, " %d", v);
            out += buf;
        }
        out += '\n';
        offset += static_cast<size_t>(count);
    }
    return writeFileAtomically(path, out, interrupter, sync);
}

Mesh readObj(const std::string& path) { return parseObj(readFile(path), path); }

namespace {

/// What an OBJ's lines give beside the Mesh: the texture coordinates and normals by their own
/// indices, and each face corner's index into them (-1 when the corner names none).
struct ObjLists {
    std::vector<glm::vec3> normals;
    std::vector<glm::vec2> texCoords;
    std::vector<int> faceNormals;
    std::vector<int> faceTexCoords;
};

/// An "f" line's corners (v, v/vt, v//vn or v/vt/vn), each index resolved (1-based, or negative
/// from the end) against the lists so far. `fail` throws.
template <class Fail>
void readObjFace(std::istringstream& ls, int group, Mesh& mesh, ObjLists& lists, const Fail& fail) {
    std::string corner;
    int count = 0;
    while (ls >> corner) {
        const auto resolve = [&](const std::string& s, size_t n) {
            const int i = std::stoi(s);
            const long r = i > 0 ? i - 1 : static_cast<long>(n) + i;
            if (i == 0 || r < 0 || static_cast<size_t>(r) >= n) fail("index out of range");
            return static_cast<int>(r);
        };
        const size_t s1 = corner.find('/');
        try {
            mesh.faceVertexIndices.push_back(resolve(corner.substr(0, s1), mesh.positions.size()));
            const size_t s2 = s1 == std::string::npos ? s1 : corner.find('/', s1 + 1);
            const std::string vt =
                s1 == std::string::npos ? std::string() : corner.substr(s1 + 1, s2 - s1 - 1);
            lists.faceTexCoords.push_back(vt.empty() ? -1 : resolve(vt, lists.texCoords.size()));
            lists.faceNormals.push_back(s2 == std::string::npos || s2 + 1 >= corner.size()
                                            ? -1
                                            : resolve(corner.substr(s2 + 1), lists.normals.size()));
        } catch (const std::logic_error&) {
            fail("malformed face corner \"" + corner + "\"");
        }
        ++count;
    }
    if (count < 3) fail("a face needs at least 3 vertices");
    mesh.faceVertexCounts.push_back(count);
    mesh.faceGroups.push_back(group);
}

/// The mesh made whole once every line is read: faces before the first `g` in OBJ's default
/// group, and the per-corner texture coordinates and normals made per vertex.
void finishObjMesh(Mesh& mesh, const ObjLists& lists, const std::string& path) {
    if (mesh.groupNames.empty()) {
        mesh.faceGroups.clear();
    } else if (std::find(mesh.faceGroups.begin(), mesh.faceGroups.end(), -1) !=
               mesh.faceGroups.end()) {
        // Faces before the first `g` line: OBJ's default group.
        const auto it = std::find(mesh.groupNames.begin(), mesh.groupNames.end(), "default");
        const int fallback = static_cast<int>(it - mesh.groupNames.begin());
        if (it == mesh.groupNames.end()) mesh.groupNames.push_back("default");
        std::replace(mesh.faceGroups.begin(), mesh.faceGroups.end(), -1, fallback);
    }
    if (!mesh.colors.empty() && mesh.colors.size() != mesh.positions.size())
        throw CacheFileError(path + ": some vertices have colours and some do not");
    // So are texture coordinates: each vertex takes the one of the first corner that names one.
    if (!lists.texCoords.empty()) {
        mesh.uvs.assign(mesh.positions.size(), glm::vec2(0.0f));
        std::vector<bool> set(mesh.positions.size(), false);
        for (size_t i = 0; i < lists.faceTexCoords.size(); ++i) {
            const int v = mesh.faceVertexIndices[i];
            if (lists.faceTexCoords[i] < 0 || set[v]) continue;
            mesh.uvs[v] = lists.texCoords[lists.faceTexCoords[i]];
            set[v] = true;
        }
    }
    // Normals are stored per vertex: take each vertex's normal from the faces that use it.
    if (!lists.normals.empty()) {
        mesh.normals.assign(mesh.positions.size(), glm::vec3(0.0f));
        for (size_t i = 0; i < lists.faceNormals.size(); ++i)
            if (lists.faceNormals[i] >= 0)
                mesh.normals[mesh.faceVertexIndices[i]] = lists.normals[lists.faceNormals[i]];
    }
}

}  // namespace

Mesh parseObj(const std::string& text, const std::string& path) {
    std::istringstream in(text);
    Mesh mesh;
    ObjLists lists;
    int group = -1;  // the current `g` group; -1 before any
    std::string line;
    int lineNo = 0;
    auto fail = [&](const std::string& what) {
        throw CacheFileError(path + ":" + std::to_string(lineNo) + ": " + what);
    };
    while (std::getline(in, line)) {
        ++lineNo;
        std::istringstream ls(line);
        std::string tag;
        if (!(ls >> tag) || tag[0] == '#') continue;
        if (tag == "v") {
            glm::vec3 p, c;
            if (!(ls >> p.x >> p.y >> p.z)) fail("malformed vertex");
            mesh.positions.push_back(p);
            if (ls >> c.x >> c.y >> c.z) mesh.colors.push_back(c);
        } else if (tag == "vt") {
            glm::vec2 t;
            if (!(ls >> t.x >> t.y)) fail("malformed texture coordinate");
            lists.texCoords.push_back(t);
        } else if (tag == "vn") {
            glm::vec3 n;
            if (!(ls >> n.x >> n.y >> n.z)) fail("malformed normal");
            lists.normals.push_back(n);
        } else if (tag == "g") {
            std::string name;
            if (!(ls >> name)) name = "default";
            const auto it = std::find(mesh.groupNames.begin(), mesh.groupNames.end(), name);
            group = static_cast<int>(it - mesh.groupNames.begin());
            if (it == mesh.groupNames.end()) mesh.groupNames.push_back(name);
        } else if (tag == "f") {
            readObjFace(ls, group, mesh, lists, fail);
        }
    }
    finishObjMesh(mesh, lists, path);
    return mesh;
}

}  // namespace blobflow
