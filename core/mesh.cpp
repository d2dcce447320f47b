#include "core/mesh.h"

#include <glm/geometric.hpp>

#include <limits>
#include <map>
#include <stdexcept>
#include <string>

namespace blobflow {

namespace {

/// Calls fn(name, member) for each per-vertex attribute of a Mesh besides its positions.
template <typename Fn>
void forEachVertexAttribute(Fn&& fn) {
    fn("normals", &Mesh::normals);
    fn("colors", &Mesh::colors);
    fn("roughness", &Mesh::roughness);
    fn("uvs", &Mesh::uvs);
    fn("velocities", &Mesh::velocities);
    fn("rest positions", &Mesh::rest);
}

/// Appends the given vertices of `mesh`, in that order, to `out`: their positions and each
/// per-vertex attribute that `mesh` has.
void appendVertices(const Mesh& mesh, const std::vector<int>& vertices, Mesh& out) {
    auto append = [&](auto& to, const auto& from) {
        if (from.empty()) return;
        to.reserve(to.size() + vertices.size());
        for (int v : vertices) to.push_back(from[v]);
    };
    append(out.positions, mesh.positions);
    forEachVertexAttribute([&](const char*, auto member) { append(out.*member, mesh.*member); });
}

}  // namespace

MeshBounds meshBounds(const Mesh& mesh) {
    MeshBounds b{glm::vec3(std::numeric_limits<float>::infinity()),
                 glm::vec3(-std::numeric_limits<float>::infinity())};
    for (const glm::vec3& p : mesh.positions) {
        b.lo = glm::min(b.lo, p);
        b.hi = glm::max(b.hi, p);
    }
    return b;
}

Mesh triangulated(const Mesh& mesh) {
    // The vertices and groups as they are; the faces made again below.
    Mesh out = mesh;
    out.faceVertexCounts.clear();
    out.faceVertexIndices.clear();
    out.faceGroups.clear();
    size_t offset = 0;
    for (size_t f = 0; f < mesh.faceVertexCounts.size(); ++f) {
        const int n = mesh.faceVertexCounts[f];
        for (int i = 1; i + 1 < n; ++i) {
            if (!mesh.faceGroups.empty()) out.faceGroups.push_back(mesh.faceGroups[f]);
            out.faceVertexCounts.push_back(3);
            out.faceVertexIndices.push_back(mesh.faceVertexIndices[offset]);
            out.faceVertexIndices.push_back(mesh.faceVertexIndices[offset + i]);
            out.faceVertexIndices.push_back(mesh.faceVertexIndices[offset + i + 1]);
        }
        offset += static_cast<size_t>(n);
    }
    return out;
}

Mesh groupSubmesh(const Mesh& mesh, int group) {
    if (group < 0 || static_cast<size_t>(group) >= mesh.groupNames.size())
        throw std::invalid_argument("groupSubmesh: no group " + std::to_string(group));
    if (mesh.faceGroups.size() != mesh.faceVertexCounts.size())
        throw std::invalid_argument("groupSubmesh: the mesh needs one group per face");
    // Mark the vertices the group's faces use, then number them in their original order.
    std::vector<int> newIndex(mesh.positions.size(), -1);
    size_t offset = 0;
    for (size_t f = 0; f < mesh.faceVertexCounts.size(); ++f) {
        const int n = mesh.faceVertexCounts[f];
        if (mesh.faceGroups[f] == group)
            for (int i = 0; i < n; ++i) newIndex[mesh.faceVertexIndices[offset + i]] = 0;
        offset += static_cast<size_t>(n);
    }
    std::vector<int> kept;
    for (size_t v = 0; v < newIndex.size(); ++v) {
        if (newIndex[v] < 0) continue;
        newIndex[v] = static_cast<int>(kept.size());
        kept.push_back(static_cast<int>(v));
    }
    Mesh out;
    appendVertices(mesh, kept, out);
    offset = 0;
    for (size_t f = 0; f < mesh.faceVertexCounts.size(); ++f) {
        const int n = mesh.faceVertexCounts[f];
        if (mesh.faceGroups[f] == group) {
            out.faceVertexCounts.push_back(n);
            for (int i = 0; i < n; ++i)
                out.faceVertexIndices.push_back(newIndex[mesh.faceVertexIndices[offset + i]]);
        }
        offset += static_cast<size_t>(n);
    }
    return out;
}

UvSeamSplit splitUvSeams(const Mesh& mesh) {
    if (mesh.uvs.size() != mesh.positions.size())
        throw std::invalid_argument("splitUvSeams: the mesh needs one uv per position");
    UvSeamSplit out;
    out.uvs = mesh.uvs;
    out.sourceVertex.resize(mesh.uvs.size());
    for (size_t i = 0; i < out.sourceVertex.size(); ++i) out.sourceVertex[i] = static_cast<int>(i);
    out.cornerIndices.reserve(mesh.faceVertexIndices.size());
    std::map<std::pair<int, int>, int> copies;  // (vertex, shift bits: 1 = u, 2 = v) -> entry
    size_t offset = 0;
    for (int n : mesh.faceVertexCounts) {
        glm::vec2 hi(-std::numeric_limits<float>::infinity()), lo(-hi);
        for (int i = 0; i < n; ++i) {
            const glm::vec2& t = mesh.uvs[mesh.faceVertexIndices[offset + i]];
            lo = glm::min(lo, t);
            hi = glm::max(hi, t);
        }
        const bool wrapU = hi.x - lo.x > 0.5f, wrapV = hi.y - lo.y > 0.5f;
        for (int i = 0; i < n; ++i) {
            const int v = mesh.faceVertexIndices[offset + i];
            const glm::vec2& t = mesh.uvs[v];
            const int shift =
                (wrapU && t.x < hi.x - 0.5f ? 1 : 0) | (wrapV && t.y < hi.y - 0.5f ? 2 : 0);
            if (shift == 0) {
                out.cornerIndices.push_back(v);
                continue;
            }
            auto [it, added] = copies.try_emplace({v, shift}, static_cast<int>(out.uvs.size()));
            if (added) {
                out.uvs.push_back(t + glm::vec2((shift & 1) ? 1.f : 0.f, (shift & 2) ? 1.f : 0.f));
                out.sourceVertex.push_back(v);
            }
            out.cornerIndices.push_back(it->second);
        }
        offset += static_cast<size_t>(n);
    }
    return out;
}

Mesh withSplitUvSeams(const Mesh& mesh) {
    if (mesh.uvs.empty()) return mesh;
    const UvSeamSplit split = splitUvSeams(mesh);
    Mesh out;
    out.faceVertexCounts = mesh.faceVertexCounts;
    out.faceVertexIndices = split.cornerIndices;
    out.faceGroups = mesh.faceGroups;
    out.groupNames = mesh.groupNames;
    appendVertices(mesh, split.sourceVertex, out);
    out.uvs = split.uvs;
    return out;
}

void computeVertexNormals(Mesh& mesh) {
    std::vector<glm::dvec3> sum(mesh.positions.size(), glm::dvec3(0.0));
    size_t offset = 0;
    for (int n : mesh.faceVertexCounts) {
        // Newell's method: the polygon's area vector, exact for planar and fine for bent quads.
        glm::dvec3 area(0.0);
        for (int i = 0; i < n; ++i) {
            const glm::dvec3 a(mesh.positions[mesh.faceVertexIndices[offset + i]]);
            const glm::dvec3 b(mesh.positions[mesh.faceVertexIndices[offset + (i + 1) % n]]);
            area += glm::cross(a, b);
        }
        for (int i = 0; i < n; ++i) sum[mesh.faceVertexIndices[offset + i]] += area;
        offset += static_cast<size_t>(n);
    }
    mesh.normals.resize(mesh.positions.size());
    for (size_t i = 0; i < sum.size(); ++i) {
        const double len = glm::length(sum[i]);
        mesh.normals[i] = len > 0.0 ? glm::vec3(sum[i] / len) : glm::vec3(0.0f, 1.0f, 0.0f);
    }
}

void validateMesh(const Mesh& mesh) {
    const size_t nv = mesh.positions.size();
    forEachVertexAttribute([&](const char* name, auto member) {
        const auto& values = mesh.*member;
        if (!values.empty() && values.size() != nv)
            throw std::invalid_argument(std::string("mesh: ") + name +
                                        " must be empty or one per position");
    });
    size_t total = 0;
    for (int n : mesh.faceVertexCounts) {
        if (n < 3) throw std::invalid_argument("mesh: a face has fewer than 3 vertices");
        total += static_cast<size_t>(n);
    }
    if (total != mesh.faceVertexIndices.size())
        throw std::invalid_argument("mesh: faceVertexIndices does not match faceVertexCounts");
    for (int i : mesh.faceVertexIndices)
        if (i < 0 || static_cast<size_t>(i) >= nv)
            throw std::invalid_argument("mesh: face vertex index " + std::to_string(i) +
                                        " out of range");
    if (!mesh.faceGroups.empty() && mesh.faceGroups.size() != mesh.faceVertexCounts.size())
        throw std::invalid_argument("mesh: faceGroups must be empty or one per face");
    for (int g : mesh.faceGroups)
        if (g < 0 || static_cast<size_t>(g) >= mesh.groupNames.size())
            throw std::invalid_argument("mesh: face group " + std::to_string(g) + " out of range");
    for (size_t i = 0; i < mesh.groupNames.size(); ++i) {
        const std::string& name = mesh.groupNames[i];
        if (name.empty() || name.find_first_of(" \t\r\n") != std::string::npos)
            throw std::invalid_argument("mesh: group name \"" + name +
                                        "\" is empty or holds whitespace");
        for (size_t j = 0; j < i; ++j)
            if (mesh.groupNames[j] == name)
                throw std::invalid_argument("mesh: group name \"" + name + "\" is given twice");
    }
}

}  // namespace blobflow
