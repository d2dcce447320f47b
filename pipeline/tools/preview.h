// Preview pictures: a frame's level set from the cache, ray traced with OpenVDB's level-set ray
// tracer (tools::LevelSetRayTracer) under a head light, from an orbit camera that frames a
// subject (a creature, a node, a point; the scene's subject by default) over every frame it
// renders: one picture, a contact sheet, or a movie (exporters/pictures/movie.h).
#pragma once

#include "core/openvdb_grids.h"
#include "core/translucency.h"

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "exporters/pictures/png.h"
#include "pipeline/run/frames.h"

namespace blobflow {

/// Camera and film of a preview. The camera orbits `target` (Y up) at `azimuthDegrees` around +Y
/// from +Z and `elevationDegrees` above the horizon, at `distance`, or where `frameBox` just
/// fits the picture.
struct PreviewRenderSettings {
    int width = 640;   ///< pixels, in [16, 8192]
    int height = 480;  ///< pixels, in [16, 8192]
    /// Pixel samples (jittered, seeded: deterministic); 1 is no anti-aliasing. In [1, 64].
    int samples = 4;
    /// Framing: the world-space box (metres) the camera frames; unset: the grid's active voxels.
    std::optional<openvdb::BBoxd> frameBox;
    /// The point looked at (metres); unset: the centre of the frame box.
    std::optional<openvdb::Vec3d> target;
    double azimuthDegrees = 35.0;    ///< any value
    double elevationDegrees = 25.0;  ///< in [-89, 89]
    /// Horizontal field of view in [1, 170] degrees; unset: a 50 mm lens on Houdini's 41.2136 mm
    /// aperture (OpenVDB's default camera), 44.7 degrees.
    std::optional<double> fovDegrees;
    /// Metres from the target, > 0; unset: the nearest at which the frame box's corners fit the
    /// picture with a 10 % margin.
    std::optional<double> distance;
};

/// The camera distance (metres) at which the box's 8 corners, seen from `target` along the
/// settings' view direction, fit both fields of view of a width x height picture with a 10 %
/// margin. @throw std::invalid_argument for an empty box.
double framingDistance(const openvdb::BBoxd& box, const openvdb::Vec3d& target,
                       const PreviewRenderSettings& settings);

/// Background colour of previews (sRGB bytes), so that tests and tools can tell it from surface.
constexpr uint8_t kPreviewBackground[3] = {46, 51, 59};

/// World-space bounding box of a grid's active voxels (metres); empty for an empty grid.
openvdb::BBoxd worldBounds(const openvdb::GridBase& grid);

/// Which voxels are translucent, for renderLevelSet: the "creature" grid's labels (an index
/// into the parts) and the translucency of each part by label; an opaque part's transmission 0.
struct TranslucentParts {
    const openvdb::FloatGrid* labels = nullptr;
    std::vector<Translucency> byLabel;
};

/// Renders a level set: a perspective camera as the settings say (by default a 50 mm lens,
/// Houdini's default aperture, looking at the box's centre from a 3/4 view, 35 degrees around +Y
/// from +Z, 25 degrees above the horizon, Y up, at the distance where the box's corners just fit
/// the picture, 10 % margin); a diffuse shader with a key light near the camera plus ambient,
/// coloured by `color` (a "Cd" grid) when given, light grey otherwise; linear colours written with
/// the sRGB curve. Where no ray hits the surface the pixel is kPreviewBackground.
/// With `translucent` (the creature labels and each label's translucency), a translucent part
/// lets the background through: each ray that hits it is traced on to the level set's far side,
/// and the share `transmission` of the pixel is the background attenuated by the thickness
/// crossed (glTF's volume: attenuationColor ^ (thickness / attenuationDistance)).
/// @throw std::invalid_argument for settings out of range or a grid that is not a level set.
RgbImage renderLevelSet(const openvdb::FloatGrid& levelSet, const PreviewRenderSettings& settings,
                        const openvdb::Vec3SGrid* color = nullptr,
                        const TranslucentParts* translucent = nullptr);

/// The level set advected by a velocity grid over `seconds` (any sign), for motion blur: each
/// active voxel x takes the value at x - v(x) seconds (trilinear, the background beyond the
/// band), v from `velocity` ("vel", m/s; 0 where it has no voxel). A semi-Lagrangian step: good
/// for motions of a few voxels, as a shutter's.
openvdb::FloatGrid::Ptr advectedLevelSet(const openvdb::FloatGrid& levelSet,
                                         const openvdb::Vec3SGrid& velocity, double seconds);

/// Tiles images of one size into a sheet, `columns` across (0: about square), row by row, with a
/// 4-pixel background-coloured margin around each tile.
/// @throw std::invalid_argument for no images or images of different sizes.
RgbImage contactSheet(const std::vector<RgbImage>& tiles, int columns = 0);

/// What `blobflow preview` renders from a cache folder.
struct PreviewRequest {
    /// Without `sheet` or `moviePath`: the one frame to render (also a turntable's). With them:
    /// the frames of the sheet or movie, the cache's whole range when unset. A frame without a
    /// .vdb is refused (a hole) unless `allowMissing`, which leaves it out and adds it to
    /// `missing` (may be null).
    std::optional<FrameRange> frames;
    bool allowMissing = false;
    std::vector<int>* missing = nullptr;
    bool sheet = false;  ///< a contact sheet (one camera for all tiles)
    /// The subject framed, over all the frames rendered (one camera for all of them):
    ///   ""           the scene's subject (the manifest's "subject"), else the union of its
    ///                creatures (the parts but "tree"), else the whole surface;
    ///   "anemone"    a part of the scene by name (manifest "parts"; the creature grid's labels);
    ///   "/anemone"   a JSON pointer of the scene file: a part ("/anemone", "/starfish",
    ///                "/tree"), or a node under "/tree" (posed from the scene file the manifest
    ///                names, so it must be readable; `transform` nodes above it move its box
    ///                with them; any other ancestor with parameters, a warp, is refused);
    ///   "x,y,z"      a point (metres): the target, the default subject framed around it.
    std::string lookAt;
    PreviewRenderSettings settings;  ///< per tile for a sheet; target and box are set here
    std::string pngPath;             ///< the picture or sheet (unless moviePath alone is given)
    std::string moviePath;  ///< a movie (.mp4 or .gif) of the frames, at the cache's frame rate
    /// > 0: a movie orbiting the one frame in `turntable` steps, a whole turn from the azimuth.
    int turntable = 0;
    /// > 0: motion blur over a shutter of this many frames, centred on the frame (0.5: half a
    /// frame): the average of kMotionBlurSamples pictures of the level set advected along its
    /// "vel" grid (advectedLevelSet) at times through the shutter. A frame without velocities
    /// is rendered still. In [0, 4].
    double motionBlurFrames = 0.0;
    /// Called after each frame rendered (done, total), from the calling thread; may be empty.
    std::function<void(size_t, size_t)> progress;
    /// Called after each frame read to frame the subject (done, total), before any is rendered
    /// (a pass over every frame: a minute or more over a whole final shot), from any thread, one
    /// call at a time; may be empty.
    std::function<void(size_t, size_t)> framingProgress;
};

/// Pictures averaged for motion blur.
inline constexpr int kMotionBlurSamples = 5;

/// What a preview rendered.
struct PreviewResult {
    std::vector<int> frames;    ///< the cache frames rendered, in order
    int pictures = 0;           ///< images rendered (a turntable's steps, a movie's frames)
    openvdb::BBoxd subjectBox;  ///< the subject's box over those frames (metres)
    openvdb::Vec3d target;      ///< where the camera looked
    double distance = 0.0;      ///< the camera's distance from it (metres)
};

/// What a camera frames: the subject's box over some frames and the point looked at.
struct SubjectView {
    openvdb::BBoxd box;     ///< metres
    openvdb::Vec3d target;  ///< the box's centre, or the point given
};

/// The subject `lookAt` (as PreviewRequest::lookAt) over DIR's frames (those without a .vdb
/// are passed over; the others are verified, readCacheVdb). @throw ConfigError for an unknown
/// subject or one in none of the frames; CacheFileError for a damaged .vdb; IoError for an
/// unreadable file. progress (done, total), if given, follows the frames read, as
/// PreviewRequest::framingProgress.
SubjectView subjectOverFrames(const std::string& dir, const std::string& lookAt,
                              const std::vector<int>& frames,
                              const std::function<void(size_t, size_t)>& progress = {});

/// Renders the request from DIR's level sets (NAME.####.vdb), frames in parallel (TBB), and
/// writes the PNG and/or the movie.
/// @throw ConfigError if DIR is not a cache, a single frame is outside its range or has no .vdb,
///        a sheet or movie has no frame with a .vdb, the subject is unknown or not in the frames,
///        or the settings are out of range; CacheFileError for a hole or a damaged .vdb
///        (verified first: readCacheVdb); IoError if a file cannot be read or written or the
///        movie encoder fails.
PreviewResult runPreview(const std::string& dir, const PreviewRequest& request);

}  // namespace blobflow
