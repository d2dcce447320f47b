// OpenVDB files: one NAME.####.vdb per frame with the level set "surface" and its metadata, and
// optionally a fog volume "density" for volume renderers.
#pragma once

#include <openvdb/openvdb.h>

#include <string>

namespace blobflow {

/// Metadata stored on the grid of every frame file.
struct VdbFrameInfo {
    int frame = 1;
    double timeSeconds = 0.0;
    std::string sceneName;
    std::string sceneHash;  ///< hash of the scene file that produced the frame
};

/// Writes the level set (its name must be "surface"), the optional colour grid "Cd", the optional
/// texture-coordinate grid "uv", the optional fog volume (written as "density", see
/// fogVolumeOf), the optional material roughness grid (written as "roughness"), the optional
/// creature label grid (written as "creature", with its metadata) and the metadata, atomically.
/// @throw IoError if the file cannot be written.
void writeVdbFrame(const std::string& path, const openvdb::FloatGrid& surface,
                   const VdbFrameInfo& info, const openvdb::Vec3SGrid* color = nullptr,
                   const openvdb::Vec3SGrid* uv = nullptr,
                   const openvdb::FloatGrid* density = nullptr,
                   const openvdb::FloatGrid* roughness = nullptr,
                   const openvdb::Int32Grid* creature = nullptr);

/// One float grid of a frame file by name (e.g. "roughness"), or null when the file has none.
/// @throw IoError if the file is unreadable or the grid is not a FloatGrid.
openvdb::FloatGrid::Ptr readVdbFloatGrid(const std::string& path, const std::string& name);

/// A fog volume of a level set, for renderers that draw volumes (Blender, Houdini's Karma):
/// openvdb::tools::sdfToFogVolume on a deep copy: 0 (inactive) outside and on the surface, rising
/// linearly across the inner half of the narrow band to 1, and 1 (active, sparse tiles) deeper
/// inside. Named "density", class fog volume, the level set's transform; the level set is untouched.
/// @throw std::invalid_argument unless levelSet is of class level set.
openvdb::FloatGrid::Ptr fogVolumeOf(const openvdb::FloatGrid& levelSet);

/// One frame read back.
struct VdbFrame {
    openvdb::FloatGrid::Ptr surface;
    openvdb::Vec3SGrid::Ptr color;  ///< null when the file has no "Cd" grid
    openvdb::Vec3SGrid::Ptr uv;     ///< null when the file has no "uv" grid
    openvdb::FloatGrid::Ptr density;  ///< null when the file has no "density" grid
    openvdb::Int32Grid::Ptr creature;  ///< null when the file has no "creature" grid
    VdbFrameInfo info;
};

/// Reads the "surface" grid, its metadata, and the "Cd", "uv", "density" and "creature" grids
/// where present.
/// @throw IoError if unreadable, without "surface", with a "Cd" or "uv" grid that is not a
/// Vec3SGrid, a "density" grid that is not a FloatGrid or a "creature" grid that is not an
/// Int32Grid.
VdbFrame readVdbFrame(const std::string& path);

}  // namespace blobflow
