// Mesh stage: a level set to a polygon mesh with OpenVDB's adaptive dual contouring.
#pragma once

#include "core/mesh.h"
#include "core/openvdb_grids.h"

#include <openvdb/util/NullInterrupter.h>

namespace blobflow {

/// Settings of the mesh stage.
struct MeshSettings {
    double isovalue = 0.0;    ///< world units; 0 is the level set's surface
    double adaptivity = 0.0;  ///< in [0, 1]: 0 keeps every cell, higher merges flat regions
    /// Polled before and after volumeToMesh (which takes none in OpenVDB 10) and while the
    /// polygons and normals are gathered: FrameInterrupted (pipeline/run/interrupt.h) when it says
    /// stop. Null: never stop.
    openvdb::util::NullInterrupter* interrupter = nullptr;
};

/// openvdb::tools::volumeToMesh of the grid: quads and triangles, wound counter-clockwise seen
/// from outside, with area-weighted vertex normals.
/// @throw std::invalid_argument for an adaptivity outside [0, 1].
Mesh meshLevelSet(const openvdb::FloatGrid& grid, const MeshSettings& settings);

/// Sets mesh.colors by trilinear sampling of a colour grid at each vertex.
void colorMesh(Mesh& mesh, const openvdb::Vec3SGrid& color);

/// A vector grid (velocities, rest positions) trilinearly sampled at each vertex, in vertex order.
std::vector<glm::vec3> sampleVec3(const Mesh& mesh, const openvdb::Vec3SGrid& grid);

/// Sets mesh.uvs from a uv grid (buildUvGrid: (u, v, 1) where mapped, 0 elsewhere) at each
/// vertex: trilinear over the 8 voxels around it that have a mapping, each coordinate taken the
/// short way round relative to the nearest of them (so that values on both sides of a seam at
/// 0 = 1 average to a value near the seam, not to 1/2), the result folded back into [0, 1].
/// Where the voxels disagree by more than kUvMaxSpread (two primitives' mappings meet, or the
/// angle's pole on an axis) the vertex takes the nearest mapped voxel's uv; (0, 0) where none of
/// the 8 has a mapping.
void uvMesh(Mesh& mesh, const openvdb::Vec3SGrid& uv);

/// Largest difference (in uv units) between a vertex's voxels that uvMesh still interpolates.
inline constexpr float kUvMaxSpread = 0.25f;

}  // namespace blobflow
