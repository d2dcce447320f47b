// Subdivide stage: Catmull-Clark subdivision of a mesh with OpenSubdiv Far.
#pragma once

#include "core/mesh.h"

#include <openvdb/util/NullInterrupter.h>

namespace blobflow {

/// Settings of the subdivide stage.
struct SubdivideSettings {
    int levels = 1;  ///< uniform refinement levels, >= 0 (0 returns the mesh unchanged)
    /// Polled between OpenSubdiv's refinement and each primvar's interpolation:
    /// FrameInterrupted (pipeline/run/interrupt.h) when it says stop. Null: never stop.
    openvdb::util::NullInterrupter* interrupter = nullptr;
};

/// Catmull-Clark subdivision (OpenSubdiv Far, uniform refinement) of a mesh of triangles and
/// quads (any n-gon is accepted). Positions and colours are interpolated as vertex primvars,
/// texture coordinates as a face-varying primvar split on its seams (so faces across a seam
/// interpolate the short way round; every refined vertex gets one uv in [0, 1]); normals are
/// recomputed on the result; face groups go to each face's child faces. After one level every
/// face is a quad.
/// @throw std::invalid_argument for a negative level count or an invalid mesh.
Mesh subdivide(const Mesh& mesh, const SubdivideSettings& settings);

}  // namespace blobflow
