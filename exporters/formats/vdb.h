// OpenVDB files: one NAME.####.vdb per frame with the level set "surface" and its metadata, and
// optionally a fog volume "density" for volume renderers.
#pragma once

#include "core/atomic_file.h"
#include "core/interrupt.h"
#include "core/openvdb_grids.h"

#include <string>

namespace blobflow {

/// Metadata stored on the grid of every frame file.
struct VdbFrameInfo {
    int frame = 1;
    double timeSeconds = 0.0;
    std::string sceneName;
    std::string sceneHash;  ///< hash of what the frame was made of (the posed scene, by its maker)
};

/// The grids of one frame file: the level set and the optional others (null when absent).
struct VdbFrameGrids {
    const openvdb::FloatGrid* surface = nullptr;    ///< the level set, named "surface"
    const openvdb::Vec3SGrid* color = nullptr;      ///< written as "Cd"
    const openvdb::Vec3SGrid* uv = nullptr;         ///< texture coordinates, written as "uv"
    const openvdb::FloatGrid* density = nullptr;    ///< a fog volume (fogVolumeOf), as "density"
    const openvdb::FloatGrid* roughness = nullptr;  ///< material roughness, as "roughness"
    const openvdb::FloatGrid* creature = nullptr;   ///< creature labels with their metadata
    /// The surface's velocity (m/s), written as "vel" (the name Houdini, Blender and Karma look
    /// for), with the metadata "units" = "m/s" and "frame_rate" (frames a second).
    const openvdb::Vec3SGrid* velocity = nullptr;
    const openvdb::Vec3SGrid* rest = nullptr;  ///< rest positions (metres), written as "rest"
    double frameRate = 0.0;                    ///< of the velocity's metadata; > 0 with velocity
    /// "Cd", "roughness" and "vel" hold only values a 16-bit half float holds (roundToHalf):
    /// they are written at 16 bits a component (OpenVDB's saveFloatAsHalf, which every reader
    /// reads back to the same floats).
    bool halfAttributes = false;
};

/// Rounds every value of the grid (its voxels, active or not, and its tiles; the background is
/// left) to the nearest value a 16-bit half float holds, so that it can be written at half
/// precision (VdbFrameGrids::halfAttributes) and read back as it is in memory.
void roundToHalf(openvdb::FloatGrid& grid);
void roundToHalf(openvdb::Vec3SGrid& grid);

/// Writes the grids (the level set first) and the metadata on the level set, atomically.
/// @param interrupter polled every kPollBytes as OpenVDB serializes the grids and as the file is
///        written (may be null: never stops).
/// @throw IoError if the file cannot be written; std::invalid_argument without a surface;
///        FrameInterrupted on a stop (the target is then left as it was).
/// @return the file's content hash (ContentHash).
std::string writeVdbFrame(const std::string& path, const VdbFrameGrids& grids,
                          const VdbFrameInfo& info,
                          openvdb::util::NullInterrupter* interrupter = nullptr,
                          FileSync sync = FileSync::BeforeRename);

/// One float grid of a frame file by name (e.g. "roughness"), or null when the file has none.
/// @throw IoError if the file is unreadable or the grid is not a FloatGrid.
openvdb::FloatGrid::Ptr readVdbFloatGrid(const std::string& path, const std::string& name);

/// A fog volume of a level set, for renderers that draw volumes (Blender, Houdini's Karma):
/// openvdb::tools::sdfToFogVolume on a deep copy: 0 (inactive) outside and on the surface, rising
/// linearly across the inner half of the narrow band to 1, and 1 (active, sparse tiles) deeper
/// inside. Named "density", class fog volume, the level set's transform; the level set is
/// untouched.
/// @throw std::invalid_argument unless levelSet is of class level set.
openvdb::FloatGrid::Ptr fogVolumeOf(const openvdb::FloatGrid& levelSet);

/// One frame read back.
struct VdbFrame {
    openvdb::FloatGrid::Ptr surface;
    openvdb::Vec3SGrid::Ptr color;     ///< null when the file has no "Cd" grid
    openvdb::Vec3SGrid::Ptr uv;        ///< null when the file has no "uv" grid
    openvdb::FloatGrid::Ptr density;   ///< null when the file has no "density" grid
    openvdb::FloatGrid::Ptr creature;  ///< null when the file has no "creature" grid
    openvdb::Vec3SGrid::Ptr velocity;  ///< null when the file has no "vel" grid
    openvdb::Vec3SGrid::Ptr rest;      ///< null when the file has no "rest" grid
    VdbFrameInfo info;
};

/// Reads the "surface" grid, its metadata, and the "Cd", "uv", "vel", "rest", "density" and
/// "creature" grids where present.
/// @throw IoError if unreadable, without "surface", with a "Cd", "uv", "vel" or "rest" grid that
/// is not a Vec3SGrid, or a "density" or "creature" grid that is not a FloatGrid.
VdbFrame readVdbFrame(const std::string& path);

}  // namespace blobflow
