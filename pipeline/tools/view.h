// The offline web viewer of a cache (`blobflow view`): a folder with index.html that plays the
// animated NAME.glb in three.js (GLTFLoader, DRACOLoader, OrbitControls; bundled at build time
// from the npm registry's `three` by esbuild), with play/pause, a frame slider showing the frame
// number and phase, orbit controls and each frame's creature state from the sidecars. It opens
// by double-click (file://) and makes no network request: the states and the Draco decoder are
// embedded in classic scripts beside index.html, and each frame of the .glb, as a still .glb of
// its own, in frames/FRAME.js, which the page loads as it needs them
// (pipeline/tools/viewer/main.js): no file is much larger than a frame, whatever the length of the
// shot.
#pragma once

#include <cstddef>
#include <string>

namespace blobflow {

/// What `blobflow view` writes.
struct ViewRequest {
    std::string outDir;  ///< the viewer's folder; empty: DIR/view
    /// What the first camera frames, as PreviewRequest::lookAt ("" : the scene's subject).
    std::string lookAt;
    double azimuthDegrees = 35.0;    ///< of the first camera, as the preview's
    double elevationDegrees = 25.0;  ///< in [-89, 89]
    bool progress = false;           ///< a progress line on stderr (a terminal)
};

/// What was written.
struct ViewResult {
    std::string indexPath;   ///< the folder's index.html
    int frames = 0;          ///< frames in the .glb's range
    int states = 0;          ///< frames with a creature state
    size_t bytes = 0;        ///< of all the folder's files
    size_t largestFile = 0;  ///< bytes of its largest file (a frame's script, or the decoder's)
};

/// The folder of the viewer's parts (bundled three.js, Draco decoder, page), made by the build;
/// BLOBFLOW_VIEWER_ASSETS overrides it.
std::string viewerAssetsDir();

/// Writes the viewer of DIR's NAME.glb (each file atomically, index.html last), over the frames
/// the .glb holds; the frames/ scripts of an earlier viewer there that it does not list are
/// removed. The .glb is read a frame at a time.
/// @throw ConfigError if DIR is not a cache, has no NAME.glb (run `blobflow export`), the
///        subject is unknown or the angles out of range; CacheFileError if the .glb is not one
///        `blobflow export` writes (damaged); IoError if a file cannot be read or written, or
///        the viewer's parts are missing (`scripts/setup.sh --viewer` builds them).
ViewResult writeViewer(const std::string& dir, const ViewRequest& request);

}  // namespace blobflow
