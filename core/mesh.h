// The one mesh value shared by the mesh, subdivide and check stages and every exporter.
#pragma once

#include <glm/common.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <cstddef>
#include <string>
#include <vector>

namespace blobflow {

/// A polygon mesh with faces of any size (the pipeline makes triangles and quads), stored the way
/// USD stores it: per-face vertex counts and the concatenated vertex indices. Faces wind
/// counter-clockwise seen from outside, so normals point out of the volume.
struct Mesh {
    std::vector<glm::vec3> positions;  ///< metres, scene space (Y up)
    std::vector<glm::vec3> normals;    ///< per vertex, unit length; empty or one per position
    std::vector<glm::vec3> colors;  ///< per vertex linear RGB in [0, 1]; empty or one per position
    /// Per vertex texture coordinates (u, v) in [0, 1], v up (USD's convention); empty or one per
    /// position. Angles wrap from 1 to 0, so a face across such a seam has corners near 0 and
    /// near 1: splitUvSeams() gives the per-corner values a renderer needs there.
    std::vector<glm::vec2> uvs;
    /// Per vertex material roughness in [0, 1]; empty or one per position. Not kept in the OBJ
    /// caches: the export stage samples it from the level set's "roughness" grid.
    std::vector<float> roughness;
    /// Per vertex velocity, metres per second, scene space: where the surface point moves at the
    /// frame's time (USD's `velocities`); empty or one per position.
    std::vector<glm::vec3> velocities;
    /// Per vertex rest position, metres: the point on the unposed body (Houdini's `rest`, USD's
    /// primvars:rest), for solid textures that stay on the skin; empty or one per position.
    std::vector<glm::vec3> rest;
    std::vector<int> faceVertexCounts;   ///< vertices of each face, >= 3
    std::vector<int> faceVertexIndices;  ///< sum(faceVertexCounts) indices into positions
    /// Per face, an index into groupNames: the scene part (creature) the face belongs to; empty
    /// (no groups) or one per face. The OBJ caches keep them as `g NAME` groups, subdivision
    /// hands them to the child faces, the .usda writes one Mesh per group.
    std::vector<int> faceGroups;
    std::vector<std::string> groupNames;  ///< distinct, non-empty, without whitespace

    size_t vertexCount() const { return positions.size(); }
    size_t faceCount() const { return faceVertexCounts.size(); }
    bool empty() const { return faceVertexCounts.empty(); }
};

/// Axis-aligned bounds of a mesh's positions; lo > hi for an empty mesh.
struct MeshBounds {
    glm::vec3 lo, hi;
};
MeshBounds meshBounds(const Mesh& mesh);

/// The mesh with every face split into a triangle fan (0, i, i+1); attributes (face groups too)
/// are kept.
Mesh triangulated(const Mesh& mesh);

/// The faces of one group (an index into mesh.groupNames) as a mesh of their own: only the
/// vertices they use, in their original order, with their normals, colours, uvs and roughness;
/// no groups. Where two groups share an edge, each part has a boundary there.
/// @throw std::invalid_argument for a group outside groupNames.
Mesh groupSubmesh(const Mesh& mesh, int group);

/// Texture coordinates per face corner, with the vertices on uv seams split.
struct UvSeamSplit {
    /// uvs[i] for i < vertexCount() is vertex i's own; after them come copies of the vertices of
    /// faces that straddle a seam, with u and/or v raised by 1 (equal under REPEAT wrapping).
    std::vector<glm::vec2> uvs;
    std::vector<int> sourceVertex;   ///< the vertex each entry of uvs belongs to
    std::vector<int> cornerIndices;  ///< per face corner (as faceVertexIndices), index into uvs
};

/// Seam splitting of mesh.uvs: on each face, a coordinate whose corner values span more than 1/2
/// is taken the short way round, by adding 1 to the corners below (the face's maximum - 1/2).
/// This assumes faces small next to the texture, as the pipeline's are (a voxel or so): a face
/// spanning half of it is taken for one across a seam. Away from seams every corner keeps its
/// vertex's uv. Deterministic; copies are appended in order of first use.
/// @throw std::invalid_argument unless the mesh has one uv per position (its faces must be valid).
UvSeamSplit splitUvSeams(const Mesh& mesh);

/// The mesh with its vertices split on uv seams (splitUvSeams): copies carry the vertex's
/// position, normal and colour, so every face reads continuous uvs from its own vertices. The
/// result has boundaries along the seams: for renderers (glTF), not for topology checks.
/// Returns the mesh unchanged when it has no uvs.
Mesh withSplitUvSeams(const Mesh& mesh);

/// Sets mesh.normals to area-weighted vertex normals of its faces.
void computeVertexNormals(Mesh& mesh);

/// Checks the invariants above. @throw std::invalid_argument naming the first broken one.
void validateMesh(const Mesh& mesh);

}  // namespace blobflow
