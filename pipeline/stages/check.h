// Check stage: topology and volume of each frame's mesh and level set, as values. The rules a CI
// job gates on and the reports made of these values are pipeline/tools/check_report.h.
#pragma once

#include "core/creature_state.h"
#include "core/interrupt.h"
#include "core/mesh.h"
#include "pipeline/stages/anemone_figures.h"

#include <optional>
#include <string>
#include <vector>

namespace blobflow {

/// Topology and volume of one mesh.
struct MeshTopology {
    size_t vertices = 0;
    size_t faces = 0;
    size_t edges = 0;             ///< distinct undirected edges
    size_t boundaryEdges = 0;     ///< edges used by exactly one face
    size_t nonManifoldEdges = 0;  ///< edges used by three faces or more
    size_t components = 0;        ///< connected components (through shared vertices)
    long long euler = 0;          ///< V - E + F
    double volume = 0.0;          ///< enclosed volume, m^3, by the divergence theorem

    bool closed() const { return boundaryEdges == 0; }
    bool manifold() const { return nonManifoldEdges == 0; }
};

/// Counts the topology of a mesh and its enclosed volume. `interrupter` (may be null) is polled
/// every so many faces and between the steps: @throw FrameInterrupted on a stop.
MeshTopology analyzeMesh(const Mesh& mesh, openvdb::util::NullInterrupter* interrupter = nullptr);

/// Total genus of a closed manifold mesh: the sum over its C components of each one's genus.
/// A closed orientable component has Euler characteristic chi_i = 2 - 2 g_i, so summing over the
/// components, sum g_i = (2 C - chi) / 2 with chi = V - E + F of the whole mesh (a sphere and a
/// torus: (2*2 - (2 + 0)) / 2 = 1). Null when the mesh is open or non-manifold, or when 2 C - chi
/// is negative or odd (a non-orientable or otherwise broken surface has no genus to report).
std::optional<long long> meshGenus(const MeshTopology& topology);

/// The check of one frame.
/// How well a frame's velocities carry its mesh to the next frame's surface, in voxels of that
/// surface: each vertex moved by v dt, against left where it is, measured by |distance| to the
/// next level set (trilinear, clamped to its band's half width). Over the moving vertices: those
/// whose v dt crosses the surface (along the vertex normal) by at least `movingVoxels` voxels,
/// since motion along the surface leaves the distance as it is.
struct AdvectionResidual {
    size_t vertices = 0;          ///< of the mesh
    size_t moving = 0;            ///< vertices whose v dt . n is at least `movingVoxels` voxels
    double stillVoxels = 0.0;     ///< mean |distance| of the moving vertices left where they are
    double advectedVoxels = 0.0;  ///< mean |distance| of the moving vertices moved by v dt
    /// stillVoxels / advectedVoxels: how many times closer the velocities bring the mesh (0 with
    /// no moving vertex).
    double gain() const { return advectedVoxels > 0.0 ? stillVoxels / advectedVoxels : 0.0; }
};

struct FrameCheck {
    int frame = 0;
    MeshTopology mesh;
    std::optional<double> levelSetVolume;  ///< m^3, inside voxels times voxel volume
    /// The creature scene's sidecar DIR/NAME_state.####.json, when the frame has one.
    std::optional<CreatureState> creature;
    /// The anemone measured on the mesh (measureAnemone), where the mesh has its group.
    std::optional<AnemoneFigures> anemone;
    /// How far the mesh's velocities carry it from the next frame's surface (advectionResidual,
    /// pipeline/stages/motion.h); unset where the mesh has no velocities or the folder has no
    /// next frame's level set.
    std::optional<AdvectionResidual> velocity;
    /// No surface in the frame: its mesh has no faces.
    bool empty() const { return mesh.faces == 0; }
};

/// Relative change of mesh volume from the previous frame of the list to each frame:
/// |V_i - V_(i-1)| / |V_(i-1)|. The first entry is null; a change from a volume of 0 is 0 when
/// the volume stays 0 and +infinity otherwise; NaN volumes give NaN. "Previous" is the previous
/// checked frame (with --frames or --shard, frames skipped in between do not count).
std::vector<std::optional<double>> volumeChanges(const std::vector<FrameCheck>& frames);

/// The swimming flexions counted from the frames' measured body axes (countFlexions over the
/// frames of the creature phase "swimming"), the running count at each frame.
std::vector<int> flexionCounts(const std::vector<FrameCheck>& frames);

}  // namespace blobflow
